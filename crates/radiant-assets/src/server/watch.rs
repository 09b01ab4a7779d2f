//! The watcher's side of hot reload: file-system events collected per file until the file
//! has been quiet for [`QUIET`], then a reload queued for every asset that depends on it.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use super::{Index, Job, QUIET};
use crate::paths::normalize;

/// Files that changed, each with the time of its first and its latest event, until it has
/// been quiet for [`QUIET`].
#[derive(Default)]
struct Pending {
    files: HashMap<PathBuf, (Instant, Instant)>,
}

impl Pending {
    /// Records an event on `path` at `now`.
    fn touch(&mut self, path: PathBuf, now: Instant) {
        let first = self.files.get(&path).map_or(now, |(first, _)| *first);
        self.files.insert(path, (first, now));
    }

    /// When the next file becomes quiet, if any is pending.
    fn next_due(&self) -> Option<Instant> {
        self.files.values().map(|(_, last)| *last + QUIET).min()
    }

    /// Removes and returns the files quiet at `now`, each with the time of its first event.
    fn take_quiet(&mut self, now: Instant) -> Vec<(PathBuf, Instant)> {
        let quiet: Vec<PathBuf> = self
            .files
            .iter()
            .filter(|(_, (_, last))| now.saturating_duration_since(*last) >= QUIET)
            .map(|(p, _)| p.clone())
            .collect();
        quiet
            .into_iter()
            .filter_map(|p| self.files.remove(&p).map(|(first, _)| (p, first)))
            .collect()
    }
}

/// Whether an event can change what a file holds. Opening, reading and closing a file that
/// was read, and changes to its metadata alone (an access time, a mode), cannot.
fn is_edit(kind: &notify::EventKind) -> bool {
    use notify::EventKind::{Access, Modify};
    use notify::event::{AccessKind, AccessMode, ModifyKind};
    match kind {
        Access(AccessKind::Close(AccessMode::Write)) => true,
        Access(_) | Modify(ModifyKind::Metadata(_)) => false,
        _ => true,
    }
}

/// Collects file-system events and, once a file has been quiet for [`QUIET`], queues a reload
/// of every asset that depends on it.
///
/// The quiet files are flushed after every event and whenever the next one falls due, so no
/// stream of events (a process reading or writing the tree in a loop) can hold a reload back.
/// Events on files no asset depends on, such as the images a `radiant watch` writes into the
/// tree it watches, are dropped as they arrive.
pub(super) fn debounce(
    events: Receiver<notify::Result<notify::Event>>,
    index: Arc<Mutex<Index>>,
    jobs: Sender<Job>,
) {
    use std::sync::mpsc::RecvTimeoutError;
    let mut pending = Pending::default();
    loop {
        let received = match pending.next_due() {
            Some(due) => events.recv_timeout(due.saturating_duration_since(Instant::now())),
            None => events.recv().map_err(|_| RecvTimeoutError::Disconnected),
        };
        match received {
            Ok(Ok(ev)) if is_edit(&ev.kind) => {
                let now = Instant::now();
                let idx = index.lock().unwrap_or_else(|e| e.into_inner());
                for p in ev.paths {
                    let p = normalize(&p);
                    if idx.by_path.contains_key(&p) {
                        pending.touch(p, now);
                    }
                }
            }
            Ok(_) | Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => return,
        }
        for (path, first) in pending.take_quiet(Instant::now()) {
            let mut idx = index.lock().unwrap_or_else(|e| e.into_inner());
            let keys = idx.by_path.get(&path).cloned().unwrap_or_default();
            for key in keys {
                let Some(path) = idx.path_of.get(&key).cloned() else {
                    continue;
                };
                let job = Job {
                    key,
                    path,
                    seq: idx.next_seq(),
                    since: first,
                    reload: true,
                    roots: idx.roots.clone(),
                };
                if jobs.send(job).is_err() {
                    return;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn a_busy_file_does_not_hold_back_a_quiet_one() {
        let t0 = Instant::now();
        let mut pending = Pending::default();
        pending.touch("a.gltf".into(), t0);
        // Another file changes every millisecond, for longer than the quiet window.
        let mut ready = Vec::new();
        for i in 1..=100u32 {
            let now = t0 + i * MS;
            pending.touch("busy.log".into(), now);
            ready.extend(pending.take_quiet(now));
        }
        assert_eq!(ready, vec![(PathBuf::from("a.gltf"), t0)]);
        assert_eq!(pending.next_due(), Some(t0 + 100 * MS + QUIET));
    }

    #[test]
    fn a_file_is_ready_once_quiet_and_reports_its_first_event() {
        let t0 = Instant::now();
        let mut pending = Pending::default();
        assert_eq!(pending.next_due(), None);
        pending.touch("a.gltf".into(), t0);
        pending.touch("a.gltf".into(), t0 + 10 * MS);
        assert_eq!(pending.next_due(), Some(t0 + 10 * MS + QUIET));
        assert!(pending.take_quiet(t0 + 10 * MS + QUIET - MS).is_empty());
        assert_eq!(
            pending.take_quiet(t0 + 10 * MS + QUIET),
            vec![(PathBuf::from("a.gltf"), t0)]
        );
        assert_eq!(pending.next_due(), None);
    }

    #[test]
    fn reads_and_metadata_are_not_edits() {
        use notify::EventKind;
        use notify::event::{
            AccessKind, AccessMode, CreateKind, DataChange, MetadataKind, ModifyKind, RemoveKind,
            RenameMode,
        };
        for kind in [
            EventKind::Access(AccessKind::Open(AccessMode::Read)),
            EventKind::Access(AccessKind::Read),
            EventKind::Access(AccessKind::Close(AccessMode::Read)),
            EventKind::Modify(ModifyKind::Metadata(MetadataKind::AccessTime)),
            EventKind::Modify(ModifyKind::Metadata(MetadataKind::Any)),
        ] {
            assert!(!is_edit(&kind), "{kind:?}");
        }
        for kind in [
            EventKind::Access(AccessKind::Close(AccessMode::Write)),
            EventKind::Create(CreateKind::File),
            EventKind::Remove(RemoveKind::File),
            EventKind::Modify(ModifyKind::Data(DataChange::Any)),
            EventKind::Modify(ModifyKind::Name(RenameMode::To)),
            EventKind::Modify(ModifyKind::Any),
            EventKind::Any,
        ] {
            assert!(is_edit(&kind), "{kind:?}");
        }
    }
}
