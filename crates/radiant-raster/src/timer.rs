//! Timing the passes without stalling: a frame's GPU times are read back by a later frame.
//!
//! Each timed frame takes one of a few slots. With timestamp queries, the frame resolves its
//! queries into the slot's buffer and maps it after submitting; without them, the slot notes
//! when the queue says the frame's work is done. Nothing waits: [`GpuTimer::collect`] polls
//! the device once and gathers the slots that have finished, and [`GpuTimer::wait`] (used by
//! [`Renderer::finish`](crate::Renderer::finish)) waits for all of them.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use radiant_scene::Shading;

use crate::context::GpuContext;
use crate::error::RenderError;
use crate::stats::{PassTimes, Timing};

/// Passes one frame can time; later passes of the same frame are drawn but not timed.
pub(crate) const MAX_TIMED_PASSES: u32 = 16;
/// Frames that may be in flight with their times unread. A frame finding every slot taken
/// waits for the oldest (the GPU is then three frames behind the CPU).
const SLOTS: usize = 3;

/// What the GPU has said about a slot's frame.
#[derive(Clone, Copy)]
enum Signal {
    Waiting,
    Done(Instant),
    Failed,
}

struct Slot {
    /// The timestamps' readback buffer (timestamp timing only).
    readback: Option<wgpu::Buffer>,
    signal: Arc<Mutex<Signal>>,
    /// The frame in flight in this slot, if any.
    frame: Option<InFlight>,
}

struct InFlight {
    number: u64,
    submission: wgpu::SubmissionIndex,
    passes: Vec<Shading>,
    submitted: Instant,
}

/// Timestamp queries and their resolve buffer, shared by the slots.
struct Queries {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
}

/// The pass timer of a renderer.
pub(crate) struct GpuTimer {
    queries: Option<Queries>,
    slots: Vec<Slot>,
    latest: Option<PassTimes>,
}

/// The slot a frame is being encoded into.
#[derive(Clone, Copy)]
pub(crate) struct SlotId(usize);

impl GpuTimer {
    pub(crate) fn new(ctx: &GpuContext) -> Self {
        let device = &ctx.device;
        let bytes = MAX_TIMED_PASSES as u64 * 16;
        let queries = ctx.adapter.timestamps.then(|| Queries {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("radiant pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: MAX_TIMED_PASSES * 2,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("radiant timestamp resolve"),
                size: bytes,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
        });
        let slots = (0..SLOTS)
            .map(|_| Slot {
                readback: queries.as_ref().map(|_| {
                    device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("radiant timestamp readback"),
                        size: bytes,
                        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                        mapped_at_creation: false,
                    })
                }),
                signal: Arc::new(Mutex::new(Signal::Waiting)),
                frame: None,
            })
            .collect();
        Self {
            queries,
            slots,
            latest: None,
        }
    }

    /// How this timer measures.
    pub(crate) fn timing(&self) -> Timing {
        if self.queries.is_some() {
            Timing::GpuTimestamps
        } else {
            Timing::CpuClock
        }
    }

    /// The times of the latest frame whose times have been read.
    pub(crate) fn latest(&self) -> Option<&PassTimes> {
        self.latest.as_ref()
    }

    /// A free slot for the frame about to be encoded: if all are taken, this waits for the
    /// oldest frame in flight.
    pub(crate) fn free_slot(&mut self, ctx: &GpuContext) -> Result<SlotId, RenderError> {
        if let Some(i) = self.slots.iter().position(|s| s.frame.is_none()) {
            return Ok(SlotId(i));
        }
        let oldest = self
            .slots
            .iter()
            .filter_map(|s| s.frame.as_ref())
            .min_by_key(|f| f.number)
            .map(|f| f.submission.clone());
        ctx.device
            .poll(wgpu::PollType::Wait {
                submission_index: oldest,
                timeout: None,
            })
            .map_err(|e| RenderError::Gpu(format!("waiting for the GPU: {e}")))?;
        self.collect(ctx)?;
        self.slots
            .iter()
            .position(|s| s.frame.is_none())
            .map(SlotId)
            .ok_or_else(|| {
                RenderError::Gpu("the GPU finished a frame but its times never arrived".into())
            })
    }

    /// The timestamp writes around pass `index` of a frame (`None` past [`MAX_TIMED_PASSES`],
    /// or without timestamp queries).
    pub(crate) fn pass_writes(&self, index: usize) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        let q = self.queries.as_ref()?;
        let index = u32::try_from(index)
            .ok()
            .filter(|&i| i < MAX_TIMED_PASSES)?;
        Some(wgpu::RenderPassTimestampWrites {
            query_set: &q.set,
            beginning_of_pass_write_index: Some(2 * index),
            end_of_pass_write_index: Some(2 * index + 1),
        })
    }

    /// Records the copy of a frame's timestamps into its slot, at the end of its encoder.
    pub(crate) fn resolve(&self, encoder: &mut wgpu::CommandEncoder, slot: SlotId, passes: usize) {
        let (Some(q), Some(readback)) = (&self.queries, &self.slots[slot.0].readback) else {
            return;
        };
        let n = timed(passes) * 2;
        if n == 0 {
            return;
        }
        encoder.resolve_query_set(&q.set, 0..n, &q.resolve, 0);
        encoder.copy_buffer_to_buffer(&q.resolve, 0, readback, 0, n as u64 * 8);
    }

    /// Notes that the frame `number`, with `passes`, was submitted in `slot` as `submission`,
    /// and asks to hear when it is done.
    pub(crate) fn submitted(
        &mut self,
        queue: &wgpu::Queue,
        slot: SlotId,
        (number, submission): (u64, wgpu::SubmissionIndex),
        passes: Vec<Shading>,
        submitted: Instant,
    ) {
        let s = &mut self.slots[slot.0];
        *lock(&s.signal) = Signal::Waiting;
        let signal = Arc::clone(&s.signal);
        let done = move |ok: bool| {
            *lock(&signal) = if ok {
                Signal::Done(Instant::now())
            } else {
                Signal::Failed
            };
        };
        match &s.readback {
            Some(buffer) if timed(passes.len()) > 0 => {
                let bytes = timed(passes.len()) as u64 * 16;
                buffer
                    .slice(..bytes)
                    .map_async(wgpu::MapMode::Read, move |r| done(r.is_ok()));
            }
            _ => queue.on_submitted_work_done(move || done(true)),
        }
        s.frame = Some(InFlight {
            number,
            submission,
            passes,
            submitted,
        });
    }

    /// Gathers the times of every finished frame, without waiting.
    pub(crate) fn collect(&mut self, ctx: &GpuContext) -> Result<(), RenderError> {
        ctx.device
            .poll(wgpu::PollType::Poll)
            .map_err(|e| RenderError::Gpu(format!("polling the GPU: {e}")))?;
        let period = ctx.queue.get_timestamp_period() as f64;
        for slot in &mut self.slots {
            // Read the signal and re-arm it in one step.
            let done_at = match std::mem::replace(&mut *lock(&slot.signal), Signal::Waiting) {
                Signal::Waiting => continue,
                Signal::Failed => {
                    slot.frame = None;
                    continue;
                }
                Signal::Done(at) => at,
            };
            let Some(frame) = slot.frame.take() else {
                continue;
            };
            let times = match &slot.readback {
                Some(buffer) if timed(frame.passes.len()) > 0 => {
                    let n = timed(frame.passes.len()) as usize;
                    let ticks: Result<Vec<u64>, _> = buffer
                        .slice(..n as u64 * 16)
                        .get_mapped_range()
                        .map(|view| bytemuck::cast_slice(&view).to_vec());
                    buffer.unmap();
                    let ticks =
                        ticks.map_err(|e| RenderError::Gpu(format!("reading pass times: {e}")))?;
                    let passes: Vec<(Shading, Duration)> = frame
                        .passes
                        .iter()
                        .zip(ticks.chunks_exact(2))
                        .map(|(&m, t)| {
                            let ns = t[1].saturating_sub(t[0]) as f64 * period;
                            (m, Duration::from_nanos(ns as u64))
                        })
                        .collect();
                    PassTimes {
                        frame: frame.number,
                        timing: Timing::GpuTimestamps,
                        total: passes.iter().map(|(_, d)| *d).sum(),
                        passes,
                    }
                }
                // A frame with nothing to draw ran no timed pass.
                Some(_) => PassTimes {
                    frame: frame.number,
                    timing: Timing::GpuTimestamps,
                    passes: Vec::new(),
                    total: Duration::ZERO,
                },
                None => PassTimes {
                    frame: frame.number,
                    timing: Timing::CpuClock,
                    total: done_at.saturating_duration_since(frame.submitted),
                    passes: Vec::new(),
                },
            };
            if self.latest.as_ref().is_none_or(|l| l.frame < times.frame) {
                self.latest = Some(times);
            }
        }
        Ok(())
    }

    /// Waits for the GPU to finish everything submitted, then gathers the times.
    pub(crate) fn wait(&mut self, ctx: &GpuContext) -> Result<(), RenderError> {
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Gpu(format!("waiting for the GPU: {e}")))?;
        self.collect(ctx)
    }
}

/// The signal's lock; a callback that panicked while holding it left a valid value.
fn lock(signal: &Mutex<Signal>) -> std::sync::MutexGuard<'_, Signal> {
    signal.lock().unwrap_or_else(|p| p.into_inner())
}

fn timed(passes: usize) -> u32 {
    (passes as u32).min(MAX_TIMED_PASSES)
}
