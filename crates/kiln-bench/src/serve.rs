//! The web suite's HTTP server on 127.0.0.1 (ES modules do not load from file://, and the pages
//! report to it): static files, kiln's page with the frame timer put in, and the pages' reports.
//!
//! - `/js/...` from the repository's `js/` folder (the pages, the plugins, three.js from npm);
//! - `/scene/NAME` from the bench's folder (the baked world, the walker);
//! - `/kiln/NAME` from the folder `kiln web` wrote, its `index.html` with the frame timer's
//!   `<script>` before `</head>`, the canvas pinned to the bench's size (the page fills the
//!   window, and a headless window's inside is smaller than its size) and the held image
//!   after `<body>`;
//! - `POST /frame?label=L` and `POST /result?label=L`: a page's last frame and its times;
//! - `/wait`, an image the pages load, answered only once the page fetched `/done`, so the
//!   page's load event (and Chromium's `--dump-dom`, which waits for it) waits for its report.
//!
//! A dozen requests a page: a thread each, `std::net` and no HTTP crate (the server reads a
//! request line, the headers it needs and a body of Content-Length bytes; nothing else).

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

/// What a page sent: its result (JSON) and its last frame (RGBA8, bottom row first).
#[derive(Default)]
pub(crate) struct Report {
    pub result: Option<serde_json::Value>,
    pub frame: Option<Vec<u8>>,
}

#[derive(Default)]
struct Shared {
    reports: HashMap<String, Report>,
    done: bool,
}

/// The running server; it stops with the process (its threads hold no files open between
/// requests).
pub(crate) struct Server {
    pub port: u16,
    shared: Arc<(Mutex<Shared>, Condvar)>,
}

/// The folders the server reads.
#[derive(Clone)]
pub(crate) struct Roots {
    /// The repository's `js/` folder.
    pub js: PathBuf,
    /// The bench's folder: `/scene/NAME`.
    pub scene: PathBuf,
    /// The folder `kiln web` wrote: `/kiln/NAME`.
    pub kiln: PathBuf,
    /// The canvas size kiln's page is given.
    pub size: (u32, u32),
}

impl Server {
    pub(crate) fn start(roots: Roots) -> anyhow::Result<Server> {
        let listener =
            TcpListener::bind("127.0.0.1:0").map_err(|e| anyhow::anyhow!("bench --suite web: cannot listen on 127.0.0.1 ({e})"))?;
        let port = listener.local_addr()?.port();
        let shared = Arc::new((Mutex::new(Shared::default()), Condvar::new()));
        let state = shared.clone();
        std::thread::spawn(move || {
            for stream in listener.incoming().flatten() {
                let (roots, state) = (roots.clone(), state.clone());
                std::thread::spawn(move || serve(stream, &roots, &state));
            }
        });
        Ok(Server { port, shared })
    }

    /// Takes what the page labelled `label` sent (empty when it sent nothing).
    pub(crate) fn take(&self, label: &str) -> Report {
        self.shared.0.lock().unwrap().reports.remove(label).unwrap_or_default()
    }
}

fn serve(mut stream: TcpStream, roots: &Roots, shared: &(Mutex<Shared>, Condvar)) {
    let Ok(mut reader) = stream.try_clone().map(BufReader::new) else { return };
    let mut line = String::new();
    if reader.read_line(&mut line).is_err() {
        return;
    }
    let mut length = 0usize;
    loop {
        let mut header = String::new();
        if reader.read_line(&mut header).map_or(true, |n| n == 0) || header == "\r\n" {
            break;
        }
        if let Some((name, value)) = header.split_once(':') {
            if name.eq_ignore_ascii_case("content-length") {
                length = value.trim().parse().unwrap_or(0);
            }
        }
    }
    // A frame is 640 x 480 x 4 bytes; nothing a page sends is near 64 MiB.
    let mut body = vec![0u8; length.min(64 << 20)];
    if reader.read_exact(&mut body).is_err() {
        return;
    }
    let target = line.split_whitespace().nth(1).unwrap_or("/");
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    let label = query.split('&').find_map(|kv| kv.strip_prefix("label=")).unwrap_or("page").to_string();
    let (status, kind, bytes) = match path {
        "/frame" | "/result" => {
            let mut s = shared.0.lock().unwrap();
            let report = s.reports.entry(label).or_default();
            if path == "/frame" {
                report.frame = Some(body);
            } else {
                report.result = serde_json::from_slice(&body).ok();
            }
            ("200 OK", "text/plain", b"ok".to_vec())
        }
        "/done" => {
            shared.0.lock().unwrap().done = true;
            shared.1.notify_all();
            ("200 OK", "text/plain", b"ok".to_vec())
        }
        "/wait" => {
            let s = shared.0.lock().unwrap();
            let (mut s, _) = shared.1.wait_timeout_while(s, Duration::from_secs(600), |s| !s.done).unwrap();
            s.done = false;
            ("204 No Content", "text/plain", Vec::new())
        }
        p if p.split('/').any(|s| s == "..") => ("403 Forbidden", "text/plain", Vec::new()),
        p => file(roots, p),
    };
    let head = format!("HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n", bytes.len());
    let _ = stream.write_all(head.as_bytes()).and_then(|_| stream.write_all(&bytes));
}

/// A file under one of the roots, kiln's index.html with the timer put in.
fn file(roots: &Roots, p: &str) -> (&'static str, &'static str, Vec<u8>) {
    let path = if let Some(name) = p.strip_prefix("/scene/") {
        roots.scene.join(name)
    } else if let Some(name) = p.strip_prefix("/kiln/") {
        roots.kiln.join(name)
    } else if let Some(rest) = p.strip_prefix("/js/") {
        roots.js.join(rest)
    } else {
        return ("404 Not Found", "text/plain", Vec::new());
    };
    let kind = match path.extension().and_then(|e| e.to_str()) {
        Some("js" | "mjs") => "text/javascript",
        Some("html") => "text/html",
        Some("glb") => "model/gltf-binary",
        Some("json") => "application/json",
        _ => "application/octet-stream",
    };
    match std::fs::read(&path) {
        Ok(bytes) if p == "/kiln/index.html" => ("200 OK", kind, with_timer(&bytes, roots.size)),
        Ok(bytes) => ("200 OK", kind, bytes),
        Err(_) => ("404 Not Found", "text/plain", Vec::new()),
    }
}

/// kiln's page as `kiln web` wrote it, with the frame timer's script first in its head (it
/// must wrap requestAnimationFrame before the page's module runs), its canvas `(w, h)` CSS
/// pixels, and the held image.
pub(crate) fn with_timer(index: &[u8], (w, h): (u32, u32)) -> Vec<u8> {
    let page = String::from_utf8_lossy(index);
    let head = format!(
        "<style>canvas {{ width: {w}px !important; height: {h}px !important; }}</style>\n<script src=\"/js/bench/frame-timer.js\"></script>\n</head>"
    );
    page.replacen("</head>", &head, 1).replacen("<body>", "<body>\n<img src=\"/wait\" alt=\"\" style=\"display: none\">", 1).into_bytes()
}

/// The repository's `js/` folder (the plugins, the pages, three.js from npm), from the
/// workspace this library was compiled in, so any working directory will do.
pub(crate) fn js_root() -> PathBuf {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../js"));
    root.canonicalize().unwrap_or_else(|_| root.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_timer_goes_first_in_kiln_s_page_and_the_held_image_into_its_body() {
        let page =
            "<html><head><title>kiln: loading</title></head>\n<body>\n<canvas></canvas><script type=\"module\">x</script></body></html>";
        let out = String::from_utf8(with_timer(page.as_bytes(), (640, 480))).unwrap();
        let (timer, module) = (out.find("frame-timer.js").unwrap(), out.find("type=\"module\"").unwrap());
        assert!(timer < out.find("</head>").unwrap() && timer < module, "{out}");
        assert!(out.find("<body>").unwrap() < out.find("/wait").unwrap(), "{out}");
        assert!(out.contains("width: 640px !important; height: 480px"), "{out}");
    }
}
