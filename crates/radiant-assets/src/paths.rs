//! Which files an asset may read: every path and URI is resolved against approved folders, and
//! one that leaves them is refused.
//!
//! A glTF's buffer and image URIs, a scene file's `model = …` paths and the paths an
//! application hands to [`AssetServer`](crate::AssetServer) all go through [`AssetRoots`]. A
//! level, a mod or a downloaded model therefore cannot make radiant read `/etc/hostname` or
//! `../secret.bin`, as Bevy's `UnapprovedPathMode::Forbid` does by default:
//!
//! - `..` is resolved lexically, as in a URI, and may not climb past a root;
//! - an absolute path, or a `file:` URI, is allowed only if it lies inside a root;
//! - percent-encoding is decoded first, so `%2e%2e/` is `../`;
//! - symbolic links are followed one at a time, and a link whose target leaves the roots is
//!   refused before anything outside is looked at.
//!
//! A refusal ([`PathError::Outside`]) names the reference and the approved folders, and
//! nothing about the file it refused: not its size, its contents, nor whether it exists.
//!
//! ```
//! use radiant_assets::paths::AssetRoots;
//!
//! let dir = std::env::temp_dir();
//! let roots = AssetRoots::new(&dir);
//! assert!(roots.resolve_uri(&dir, "textures/../textures/a.png").is_ok());
//! assert!(roots.resolve_uri(&dir, "../secret.bin").is_err());
//! assert!(roots.resolve_uri(&dir, "file:///etc/hostname").is_err());
//! assert!(AssetRoots::any().resolve_uri(&dir, "/etc/hostname").is_ok());
//! ```
//!
//! The check is made when a file is opened. A folder that is swapped for a link between the
//! check and the read is not caught; the roots are meant to keep data from reaching outside,
//! not to defend against another process racing the loader.

use std::ffi::OsString;
use std::path::{Component, Path, PathBuf};

use thiserror::Error;

/// How many symbolic links one path may pass through (Linux's own limit is 40).
const MAX_LINKS: usize = 40;

/// Why a path or URI was not resolved.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum PathError {
    /// The reference leaves every approved folder.
    #[error("`{reference}` is outside the approved asset folders ({roots}); refused")]
    Outside {
        /// The path or URI as written.
        reference: String,
        /// The approved folders, for the message.
        roots: String,
    },
    /// A URI with a scheme other than `file:` (or `data:`, which is not a path).
    #[error(
        "`{reference}`: {scheme}: URIs are not supported (only relative paths, file: and data:)"
    )]
    Scheme {
        /// The URI as written.
        reference: String,
        /// Its scheme.
        scheme: String,
    },
    /// More than 40 symbolic links, or a loop of them.
    #[error("`{reference}`: too many levels of symbolic links")]
    TooManyLinks {
        /// The path or URI as written.
        reference: String,
    },
}

/// The folders assets may be read from. See the [module docs](self).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AssetRoots {
    /// Canonical, absolute folders.
    roots: Vec<PathBuf>,
    /// Whether any path is allowed (the application said so explicitly).
    any: bool,
}

impl AssetRoots {
    /// Only `root` and what lies below it. The folder is made absolute and its links resolved
    /// (if it does not exist yet, it is used as given, made absolute).
    pub fn new(root: impl AsRef<Path>) -> Self {
        Self {
            roots: vec![canonical_dir(root.as_ref())],
            any: false,
        }
    }

    /// Every path on the machine: for tools that are pointed at files by their user, never for
    /// data from elsewhere.
    pub fn any() -> Self {
        Self {
            roots: Vec::new(),
            any: true,
        }
    }

    /// Also allows `dir` and what lies below it.
    pub fn approve(&mut self, dir: impl AsRef<Path>) {
        let dir = canonical_dir(dir.as_ref());
        if !self.roots.contains(&dir) {
            self.roots.push(dir);
        }
    }

    /// Allows every path from now on. See [`any`](Self::any).
    pub fn allow_any(&mut self) {
        self.any = true;
    }

    /// Whether every path is allowed.
    pub fn allows_any(&self) -> bool {
        self.any
    }

    /// The approved folders, canonical, in the order they were approved.
    pub fn folders(&self) -> &[PathBuf] {
        &self.roots
    }

    /// Resolves a URI from a file in `base` (a glTF's buffer or image): a relative reference,
    /// percent-encoded, or a `file:` URI. `data:` URIs hold no path and are the caller's.
    pub fn resolve_uri(&self, base: &Path, uri: &str) -> Result<PathBuf, PathError> {
        let decode = |s: &str| {
            percent_encoding::percent_decode_str(s)
                .decode_utf8_lossy()
                .into_owned()
        };
        let path = match scheme(uri) {
            None => PathBuf::from(decode(uri)),
            Some(s) if s.eq_ignore_ascii_case("file") => {
                let rest = &uri[s.len() + 1..];
                // file:///abs and file://localhost/abs are absolute; file:/abs too. A host
                // other than localhost names another machine, which is never approved.
                let local = match rest.strip_prefix("//") {
                    Some(authority) => match authority.find('/') {
                        Some(0) => authority,
                        Some(i) if authority[..i].eq_ignore_ascii_case("localhost") => {
                            &authority[i..]
                        }
                        _ => return Err(self.outside(uri)),
                    },
                    None => rest,
                };
                PathBuf::from(decode(local))
            }
            Some(s) => {
                return Err(PathError::Scheme {
                    reference: uri.to_string(),
                    scheme: s.to_string(),
                });
            }
        };
        self.confine(&base.join(path), uri)
    }

    /// Resolves a file-system path, relative to `base` unless it is absolute.
    pub fn resolve_path(&self, base: &Path, path: &Path) -> Result<PathBuf, PathError> {
        self.confine(&base.join(path), &path.display().to_string())
    }

    /// Checks an absolute path, and returns it with `.`, `..` and its links resolved, as far
    /// as it exists. `reference` is what the error calls it.
    pub fn confine(&self, path: &Path, reference: &str) -> Result<PathBuf, PathError> {
        let path = normalize(&absolute(path));
        if self.any {
            return Ok(path);
        }
        let mut rest: Vec<OsString> = Vec::new();
        let mut real = self.enter(&path, &mut rest, reference)?;
        let mut links = 0;
        // `rest` holds the components still to walk, last first.
        while let Some(c) = rest.pop() {
            let next = real.join(&c);
            match std::fs::symlink_metadata(&next) {
                Ok(meta) if meta.file_type().is_symlink() => {
                    links += 1;
                    if links > MAX_LINKS {
                        return Err(PathError::TooManyLinks {
                            reference: reference.to_string(),
                        });
                    }
                    let Ok(target) = std::fs::read_link(&next) else {
                        return Err(self.outside(reference));
                    };
                    // The target is checked before anything at it is looked at.
                    let target = normalize(&real.join(target));
                    real = self.enter(&target, &mut rest, reference)?;
                }
                Ok(_) => real = next,
                // Nothing more exists below here, so nothing can lead out: the read will fail
                // with the file's own error.
                Err(_) => {
                    real = next;
                    while let Some(c) = rest.pop() {
                        real.push(c);
                    }
                }
            }
        }
        Ok(real)
    }

    /// Finds the root `path` lies in, and pushes the components below it onto `rest` (so that
    /// they pop in order). Returns the root.
    fn enter(
        &self,
        path: &Path,
        rest: &mut Vec<OsString>,
        reference: &str,
    ) -> Result<PathBuf, PathError> {
        let root = self
            .roots
            .iter()
            .filter(|r| path.starts_with(r))
            .max_by_key(|r| r.components().count())
            .ok_or_else(|| self.outside(reference))?;
        let below = path.strip_prefix(root).unwrap_or(Path::new(""));
        let at = rest.len();
        rest.extend(below.components().map(|c| c.as_os_str().to_owned()));
        rest[at..].reverse();
        Ok(root.clone())
    }

    fn outside(&self, reference: &str) -> PathError {
        let roots = if self.roots.is_empty() {
            "none".to_string()
        } else {
            self.roots
                .iter()
                .map(|r| r.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        PathError::Outside {
            reference: reference.to_string(),
            roots,
        }
    }
}

/// The scheme of a URI (`http` in `http://…`), if it has one. A single letter is a Windows
/// drive (`C:/…`), not a scheme.
fn scheme(uri: &str) -> Option<&str> {
    let end = uri.find(':')?;
    let s = &uri[..end];
    let mut chars = s.chars();
    let first = chars.next()?;
    let valid = first.is_ascii_alphabetic()
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'));
    (valid && s.len() > 1).then_some(s)
}

fn absolute(p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(p)
    }
}

fn canonical_dir(dir: &Path) -> PathBuf {
    std::fs::canonicalize(dir).unwrap_or_else(|_| normalize(&absolute(dir)))
}

/// Removes `.` and resolves `..` lexically (`..` at the top stays at the top).
pub(crate) fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Dir(PathBuf);

    impl Dir {
        fn new(name: &str) -> Self {
            let p =
                std::env::temp_dir().join(format!("radiant-paths-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&p);
            std::fs::create_dir_all(p.join("assets/textures")).unwrap();
            std::fs::write(p.join("assets/textures/a.png"), b"png").unwrap();
            std::fs::write(p.join("secret.bin"), b"secret").unwrap();
            Self(std::fs::canonicalize(p).unwrap())
        }
    }

    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn refused(r: Result<PathBuf, PathError>) -> bool {
        matches!(r, Err(PathError::Outside { .. }))
    }

    #[test]
    fn references_inside_resolve_and_those_outside_are_refused() {
        let d = Dir::new("refs");
        let assets = d.0.join("assets");
        let roots = AssetRoots::new(&assets);
        let a = assets.join("textures/a.png");
        for ok in [
            "textures/a.png",
            "textures/../textures/a.png",
            "./textures/./a.png",
            "textures%2Fa.png",
            "textures/%61.png",
        ] {
            assert_eq!(roots.resolve_uri(&assets, ok), Ok(a.clone()), "{ok}");
        }
        let file_uri = format!("file://{}", a.display());
        assert_eq!(roots.resolve_uri(&assets, &file_uri), Ok(a.clone()));
        let localhost = format!("file://localhost{}", a.display());
        assert_eq!(roots.resolve_uri(&assets, &localhost), Ok(a.clone()));
        for bad in [
            "../secret.bin",
            "textures/../../secret.bin",
            "%2e%2e/secret.bin",
            "%2E%2E%2Fsecret.bin",
            "/etc/hostname",
            "file:///etc/hostname",
            "file:/etc/hostname",
            "file://otherhost/etc/hostname",
            "file:../secret.bin",
        ] {
            assert!(refused(roots.resolve_uri(&assets, bad)), "{bad}");
        }
        assert!(matches!(
            roots.resolve_uri(&assets, "http://example.com/a.bin"),
            Err(PathError::Scheme { .. })
        ));
        // A missing file inside the root resolves; reading it fails with its own error.
        assert_eq!(
            roots.resolve_uri(&assets, "textures/none.png"),
            Ok(assets.join("textures/none.png"))
        );
    }

    #[test]
    fn the_refusal_says_nothing_about_the_file() {
        let d = Dir::new("quiet");
        let assets = d.0.join("assets");
        let roots = AssetRoots::new(&assets);
        let exists = roots.resolve_uri(&assets, "../secret.bin").unwrap_err();
        let missing = roots.resolve_uri(&assets, "../no-such.bin").unwrap_err();
        let text = |e: PathError| e.to_string().replace("no-such", "secret");
        assert_eq!(
            text(exists.clone()),
            text(missing),
            "existence must not show"
        );
        assert_eq!(
            exists.to_string(),
            format!(
                "`../secret.bin` is outside the approved asset folders ({}); refused",
                assets.display()
            )
        );
    }

    #[cfg(unix)]
    #[test]
    fn links_out_of_the_root_are_refused_and_links_within_it_followed() {
        let d = Dir::new("links");
        let assets = d.0.join("assets");
        std::os::unix::fs::symlink(d.0.join("secret.bin"), assets.join("out.bin")).unwrap();
        std::os::unix::fs::symlink(&d.0, assets.join("up")).unwrap();
        std::os::unix::fs::symlink("textures/a.png", assets.join("in.png")).unwrap();
        std::os::unix::fs::symlink(d.0.join("gone"), assets.join("dangling")).unwrap();
        std::os::unix::fs::symlink("loop", assets.join("loop")).unwrap();
        let roots = AssetRoots::new(&assets);
        assert!(refused(roots.resolve_uri(&assets, "out.bin")));
        assert!(refused(roots.resolve_uri(&assets, "up/secret.bin")));
        assert!(refused(
            roots.resolve_uri(&assets, "up/assets/textures/a.png")
        ));
        assert!(
            refused(roots.resolve_uri(&assets, "dangling/x.bin")),
            "a link out is refused whether or not its target exists"
        );
        assert_eq!(
            roots.resolve_uri(&assets, "in.png"),
            Ok(assets.join("textures/a.png"))
        );
        assert!(matches!(
            roots.resolve_uri(&assets, "loop"),
            Err(PathError::TooManyLinks { .. })
        ));
        // Approving the parent lets the links out through.
        let mut wider = roots.clone();
        wider.approve(&d.0);
        assert_eq!(
            wider.resolve_uri(&assets, "out.bin"),
            Ok(d.0.join("secret.bin"))
        );
    }

    #[test]
    fn approved_folders_and_any_path() {
        let d = Dir::new("approve");
        let assets = d.0.join("assets");
        let mut roots = AssetRoots::new(&assets);
        let secret = d.0.join("secret.bin");
        assert!(refused(roots.resolve_path(&assets, &secret)));
        roots.approve(&d.0);
        assert_eq!(roots.resolve_path(&assets, &secret), Ok(secret.clone()));
        assert_eq!(
            AssetRoots::any().resolve_uri(&assets, "../secret.bin"),
            Ok(secret)
        );
    }

    #[test]
    fn schemes_and_drive_letters() {
        assert_eq!(scheme("http://x"), Some("http"));
        assert_eq!(scheme("file:///x"), Some("file"));
        assert_eq!(scheme("a+b.c-d:x"), Some("a+b.c-d"));
        assert_eq!(scheme("C:/x"), None);
        assert_eq!(scheme("textures/a:b.png"), None);
        assert_eq!(scheme("a.png"), None);
    }
}
