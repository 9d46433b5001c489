//! Reading the files a glTF file names: the file-access rule.
//!
//! A downloaded glTF file must not make kiln read (and `kiln bake` embed) files that are not
//! part of the asset. So an external URI resolves relative to the glTF file's folder and must
//! stay inside that folder after percent-decoding, normalisation and symlink resolution.
//! Absolute paths (`/etc/passwd`, `file:///…`, `C:\…`, `\\server\share`) are refused, and so is
//! any URI scheme but `data:`. [`ImportOptions::allowed_dirs`](super::ImportOptions) widens the
//! rule: a URI may also resolve (relative or absolute) into one of those folders. Only regular
//! files are read: a device or FIFO would never end, or never start.

use base64::Engine;
use std::path::{Component, Path, PathBuf};

/// Refuse files larger than this before reading them: no real level comes near it, and a
/// hostile file should not make kiln read gigabytes.
pub(super) const MAX_FILE_BYTES: u64 = 2 << 30;

/// Where an import may read files from: the asset's folder and the allowed folders.
#[derive(Clone, Debug, Default)]
pub(super) struct Access {
    /// The asset's folder as given (relative URIs are joined to it).
    base: PathBuf,
    /// `base` with symlinks resolved, if it exists.
    canonical_base: Option<PathBuf>,
    /// The allowed folders with symlinks resolved (those that do not exist are dropped: they
    /// hold nothing to read).
    allowed: Vec<PathBuf>,
}

impl Access {
    pub(super) fn new(base: &Path, allowed_dirs: &[PathBuf]) -> Self {
        let base = if base.as_os_str().is_empty() { PathBuf::from(".") } else { base.to_path_buf() };
        Access {
            canonical_base: base.canonicalize().ok(),
            base,
            allowed: allowed_dirs.iter().filter_map(|d| d.canonicalize().ok()).collect(),
        }
    }

    /// The folder relative URIs resolve against.
    pub(super) fn base(&self) -> &Path {
        &self.base
    }

    fn shown_base(&self) -> std::path::Display<'_> {
        self.canonical_base.as_deref().unwrap_or(&self.base).display()
    }

    fn inside(&self, path: &Path) -> bool {
        self.canonical_base.iter().chain(&self.allowed).any(|dir| path.starts_with(dir))
    }

    fn outside(&self, uri: &str) -> String {
        format!(
            "{uri:?}: resolves outside the asset's folder {} (kiln reads only files inside it; pass --allow-path DIR to allow another folder)",
            self.shown_base()
        )
    }

    /// Reads a data: URI, or the file a URI names if the rule allows it. Errors start with
    /// the URI in quotes.
    pub(super) fn read_uri(&self, uri: &str) -> Result<Vec<u8>, String> {
        if let Some(rest) = uri.strip_prefix("data:") {
            return decode_data_uri(rest).map_err(|e| format!("{}: {e}", shorten(uri)));
        }
        let path = self.resolve(uri)?;
        read_regular_file(&path).map_err(|e| format!("{uri:?}: cannot read {}: {e}", path.display()))
    }

    /// The file a non-data URI names, checked against the rule; its symlinks resolved.
    fn resolve(&self, uri: &str) -> Result<PathBuf, String> {
        let path = uri_path(uri).map_err(|e| format!("{uri:?}: {e}"))?;
        if looks_absolute(&path) {
            let path = Path::new(&path);
            // Absolute paths are never relative to the asset; only an allowed folder admits one.
            if path.is_absolute() && self.allowed.iter().any(|d| lexical(path).starts_with(d)) {
                let canonical = path.canonicalize().map_err(|e| format!("{uri:?}: cannot read {}: {e}", path.display()))?;
                if self.allowed.iter().any(|d| canonical.starts_with(d)) {
                    return Ok(canonical);
                }
            }
            return Err(format!(
                "{uri:?}: is an absolute path (kiln reads only files inside the asset's folder {}; pass --allow-path DIR to allow another folder)",
                self.shown_base()
            ));
        }
        let joined = self.base.join(&path);
        let canonical = match joined.canonicalize() {
            Ok(c) => c,
            Err(e) => {
                // Say "outside" before "missing" so that a hostile file cannot probe which files
                // exist outside the folder.
                let lexically = self.canonical_base.as_ref().map(|b| lexical(&b.join(&path)));
                if lexically.is_some_and(|l| !self.inside(&l)) {
                    return Err(self.outside(uri));
                }
                return Err(format!("{uri:?}: cannot read {}: {e}", joined.display()));
            }
        };
        if !self.inside(&canonical) {
            return Err(self.outside(uri));
        }
        Ok(canonical)
    }
}

/// The path a URI names, percent-decoded. Refuses every scheme but `file:` (whose absolute
/// paths then fail the absolute-path rule).
fn uri_path(uri: &str) -> Result<String, String> {
    let rest = match scheme(uri) {
        None => uri,
        Some(s) if s.eq_ignore_ascii_case("file") => {
            let rest = &uri[s.len() + 1..];
            match rest.strip_prefix("//") {
                // file:///abs (empty authority) or file://localhost/abs: an absolute path.
                Some(r) if r.starts_with('/') => r,
                Some(r) if r.len() >= 9 && r[..9].eq_ignore_ascii_case("localhost") && r[9..].starts_with('/') => &r[9..],
                Some(_) => return Err("a file: URI naming another host (a network path) is refused".into()),
                None => rest,
            }
        }
        Some(s) => return Err(format!("kiln reads only data: URIs and files, not {s}: URIs")),
    };
    let decoded = percent_decode(rest);
    if decoded.contains('\0') {
        return Err("the path holds a NUL byte".into());
    }
    Ok(decoded)
}

/// A URI's scheme (RFC 3986: a letter, then letters, digits, `+`, `-`, `.`, then `:`). A single
/// letter is a Windows drive, not a scheme.
fn scheme(uri: &str) -> Option<&str> {
    let end = uri.find(':')?;
    let s = &uri[..end];
    let mut chars = s.chars();
    let first_ok = chars.next().is_some_and(|c| c.is_ascii_alphabetic());
    (first_ok && s.len() > 1 && chars.all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))).then_some(s)
}

/// Absolute on any system kiln runs on: a root (`/`, `\`, so UNC `\\server` and `//server`
/// too) or a Windows drive letter (`C:`).
fn looks_absolute(path: &str) -> bool {
    let b = path.as_bytes();
    path.starts_with(['/', '\\']) || (b.len() >= 2 && b[0].is_ascii_alphabetic() && b[1] == b':') || Path::new(path).has_root()
}

/// `path` with `.` and `..` removed without touching the file system (`..` at the root stays
/// at the root).
fn lexical(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Regular files only, and at most [`MAX_FILE_BYTES`].
pub(super) fn read_regular_file(path: &Path) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!("{} bytes, more than kiln accepts ({MAX_FILE_BYTES})", meta.len()));
    }
    std::fs::read(path).map_err(|e| e.to_string())
}

fn decode_data_uri(rest: &str) -> Result<Vec<u8>, String> {
    let (meta, payload) = rest.split_once(',').ok_or("malformed data: URI (no comma)")?;
    if !meta.ends_with(";base64") {
        return Err("data: URIs must be base64-encoded".into());
    }
    base64::engine::general_purpose::STANDARD.decode(payload.trim()).map_err(|e| format!("bad base64 in a data: URI: {e}"))
}

/// A data: URI can be megabytes long: errors quote only its start.
fn shorten(uri: &str) -> String {
    match uri.char_indices().nth(40) {
        Some((i, _)) => format!("{:?}", format!("{}…", &uri[..i])),
        None => format!("{uri:?}"),
    }
}

/// URIs in glTF are percent-encoded (spaces as %20).
pub(super) fn percent_decode(s: &str) -> String {
    let hex = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push(h << 4 | l);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `<tmp>/kiln-files-<test>/{asset/{scene.bin,sub/},outside.bin,allowed/tex.png}`.
    fn layout(test: &str) -> PathBuf {
        let root = std::env::temp_dir().join(format!("kiln-files-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(root.join("asset/sub")).unwrap();
        std::fs::create_dir_all(root.join("allowed")).unwrap();
        std::fs::write(root.join("asset/scene.bin"), b"inside").unwrap();
        std::fs::write(root.join("asset/a b.bin"), b"spaced").unwrap();
        std::fs::write(root.join("outside.bin"), b"secret").unwrap();
        std::fs::write(root.join("allowed/tex.png"), b"allowed").unwrap();
        root
    }

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b"), "a b");
        assert_eq!(percent_decode("%2e%2E/x"), "../x");
        assert_eq!(percent_decode("100%"), "100%");
        assert_eq!(percent_decode("%4"), "%4");
        assert_eq!(percent_decode("%zz"), "%zz");
    }

    #[test]
    fn files_inside_the_folder_are_read() {
        let root = layout("inside");
        let a = Access::new(&root.join("asset"), &[]);
        assert_eq!(a.read_uri("scene.bin").unwrap(), b"inside");
        assert_eq!(a.read_uri("./sub/../scene.bin").unwrap(), b"inside");
        assert_eq!(a.read_uri("a%20b.bin").unwrap(), b"spaced");
        assert_eq!(a.read_uri("../asset/scene.bin").unwrap(), b"inside");
        assert_eq!(a.read_uri("data:application/octet-stream;base64,aGk=").unwrap(), b"hi");
        let _ = std::fs::remove_dir_all(root);
    }

    #[test]
    fn escapes_are_refused() {
        let root = layout("escapes");
        let a = Access::new(&root.join("asset"), &[]);
        let outside = root.join("outside.bin");
        let cases = [
            ("../outside.bin", "resolves outside"),
            ("%2e%2e/outside.bin", "resolves outside"),
            ("%2E%2E%2Foutside.bin", "resolves outside"),
            ("sub/../../outside.bin", "resolves outside"),
            ("../missing.bin", "resolves outside"),
            ("../../../../../../../../etc/passwd", "resolves outside"),
            ("/etc/passwd", "absolute path"),
            ("%2Fetc%2Fpasswd", "absolute path"),
            ("file:///etc/passwd", "absolute path"),
            ("file://localhost/etc/passwd", "absolute path"),
            ("file://server/share/x.bin", "another host"),
            ("C:/Windows/win.ini", "absolute path"),
            ("c:%5CWindows%5Cwin.ini", "absolute path"),
            ("\\\\server\\share\\x.bin", "absolute path"),
            ("//server/share/x.bin", "absolute path"),
            ("https://example.com/x.bin", "not https: URIs"),
        ];
        for (uri, want) in cases {
            let e = a.read_uri(uri).expect_err(uri);
            assert!(e.contains(want) && e.contains(&format!("{uri:?}")), "{uri}: {e}");
        }
        let abs = outside.to_str().unwrap();
        assert!(a.read_uri(abs).unwrap_err().contains("absolute path"));
        let _ = std::fs::remove_dir_all(root);
    }

    #[cfg(unix)]
    #[test]
    fn symlinks_out_of_the_folder_are_refused() {
        let root = layout("symlinks");
        std::os::unix::fs::symlink(root.join("outside.bin"), root.join("asset/link.bin")).unwrap();
        std::os::unix::fs::symlink(&root, root.join("asset/sub/up")).unwrap();
        std::os::unix::fs::symlink(root.join("asset/scene.bin"), root.join("asset/inner.bin")).unwrap();
        let a = Access::new(&root.join("asset"), &[]);
        assert!(a.read_uri("link.bin").unwrap_err().contains("resolves outside"));
        assert!(a.read_uri("sub/up/outside.bin").unwrap_err().contains("resolves outside"));
        assert_eq!(a.read_uri("inner.bin").unwrap(), b"inside");
        let _ = std::fs::remove_dir_all(root);
    }

    #[test]
    fn allowed_folders_widen_the_rule() {
        let root = layout("allowed");
        let a = Access::new(&root.join("asset"), &[root.join("allowed")]);
        assert_eq!(a.read_uri("../allowed/tex.png").unwrap(), b"allowed");
        let abs = root.join("allowed/tex.png");
        assert_eq!(a.read_uri(abs.to_str().unwrap()).unwrap(), b"allowed");
        assert!(a.read_uri("../outside.bin").unwrap_err().contains("resolves outside"));
        assert!(a.read_uri("../allowed/../outside.bin").unwrap_err().contains("resolves outside"));
        assert!(a.read_uri(root.join("outside.bin").to_str().unwrap()).unwrap_err().contains("absolute path"));
        let _ = std::fs::remove_dir_all(root);
    }

    #[test]
    fn only_regular_files() {
        let root = layout("regular");
        let a = Access::new(&root.join("asset"), &[]);
        assert!(a.read_uri("sub").unwrap_err().contains("not a regular file"));
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink("/dev/zero", root.join("asset/zero")).unwrap();
            assert!(a.read_uri("zero").unwrap_err().contains("resolves outside"));
            let dev = Access::new(&root.join("asset"), &[PathBuf::from("/dev")]);
            assert!(dev.read_uri("zero").unwrap_err().contains("not a regular file"));
        }
        let _ = std::fs::remove_dir_all(root);
    }
}
