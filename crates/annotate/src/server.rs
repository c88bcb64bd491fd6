//! The HTTP side: routes as a pure function of a request ([`App::respond`], unit-tested without
//! sockets), and a small tiny_http adapter that serves them on 127.0.0.1 ([`serve`]).
//!
//! Routes: `GET /` `/app.js` `/style.css` (embedded assets), `GET /api/session` (the page's view),
//! `GET /media/<n>` (image n of the folder: only listed files are reachable, by number),
//! `GET /video` (the video file, with Range), `POST /api/media` (picture size and video frame
//! count as the page measured them), `POST /api/frame` (one frame's 12 joints: saved at once),
//! `POST /api/reconstruct` (3D poses of the complete frames, pose3d JSON), `POST /api/quit`.

use crate::session::{JointState, Session};
use crate::Source;
use pointlight_lift::pose2d;
use pointlight_skeleton::{pose3d, Endpoint, Joint, Segment, JOINT_COUNT};
use serde::Deserialize;
use serde_json::{json, Value};
use std::io::{Read, Seek, SeekFrom};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

/// Largest request body accepted: one frame's joints take well under 1 kB.
pub const MAX_BODY_BYTES: usize = 64 * 1024;

/// Worker threads: a video response may block one while the browser reads slowly; saves go on.
const THREADS: usize = 4;

const INDEX_HTML: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const STYLE_CSS: &str = include_str!("../assets/style.css");

/// "Reconstruct now": the complete frames in, 3D poses or a message for the page out.
pub type Reconstructor = dyn Fn(&pose2d::Document) -> Result<pose3d::Document, String> + Send + Sync;

/// One request as the routes see it.
#[derive(Clone, Copy, Debug)]
pub struct Request<'a> {
    pub method: &'a str,
    /// Path and optional query, as sent.
    pub url: &'a str,
    pub range: Option<&'a str>,
    pub content_type: Option<&'a str>,
    pub body: &'a [u8],
}

#[derive(Clone, Debug, PartialEq)]
pub enum Body {
    Bytes(Vec<u8>),
    /// `len` bytes of a file from `start` (a whole image, or a range of the video).
    File {
        path: PathBuf,
        start: u64,
        len: u64,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Reply {
    pub status: u16,
    pub content_type: &'static str,
    pub headers: Vec<(&'static str, String)>,
    pub body: Body,
}

impl Reply {
    fn bytes(status: u16, content_type: &'static str, body: impl Into<Vec<u8>>) -> Reply {
        Reply { status, content_type, headers: Vec::new(), body: Body::Bytes(body.into()) }
    }

    fn json(status: u16, value: &Value) -> Reply {
        Reply::bytes(status, "application/json", value.to_string())
    }

    fn error(status: u16, message: impl std::fmt::Display) -> Reply {
        Reply::json(status, &json!({ "error": message.to_string() }))
    }
}

/// The state behind the routes: the source, the session (one lock: saves are serialised), and
/// the reconstruction to run on request.
pub struct App {
    source: Source,
    session: Mutex<Session>,
    reconstruct: Box<Reconstructor>,
    quit: AtomicBool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MediaBody {
    image_size: [f64; 2],
    frame_count: Option<u64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameBody {
    frame: u64,
    joints: [JointState; JOINT_COUNT],
}

/// The joints whose mean is a segment end: the drawing code needs no copy of the skeleton.
fn endpoint_joints(e: Endpoint) -> Vec<usize> {
    match e {
        Endpoint::Joint(j) => vec![j.index()],
        Endpoint::MidHip => vec![Joint::LeftHip.index(), Joint::RightHip.index()],
        Endpoint::MidShoulder => vec![Joint::LeftShoulder.index(), Joint::RightShoulder.index()],
    }
}

/// `Range: bytes=a-b | a- | -n` as an inclusive byte span of a `len`-byte file. `Ok(None)` means
/// "send the whole file" (no header, another unit, several ranges or a malformed one, which RFC 9110
/// lets a server ignore); `Err` means unsatisfiable (416).
fn parse_range(header: Option<&str>, len: u64) -> Result<Option<(u64, u64)>, ()> {
    let Some(spec) = header.and_then(|h| h.trim().strip_prefix("bytes=")) else { return Ok(None) };
    let Some((a, b)) = spec.split_once('-').filter(|_| !spec.contains(',')) else { return Ok(None) };
    let (a, b) = (a.trim(), b.trim());
    let span = match (a.parse::<u64>(), b.parse::<u64>()) {
        (Ok(start), Ok(end)) if start <= end => (start, end.min(len.saturating_sub(1))),
        (Ok(start), Err(_)) if b.is_empty() => (start, len.saturating_sub(1)),
        (Err(_), Ok(n)) if a.is_empty() => match n {
            0 => return Err(()),
            n => (len.saturating_sub(n), len.saturating_sub(1)),
        },
        _ => return Ok(None),
    };
    if span.0 >= len {
        return Err(());
    }
    Ok(Some(span))
}

impl App {
    pub fn new(source: Source, session: Session, reconstruct: Box<Reconstructor>) -> App {
        App { source, session: Mutex::new(session), reconstruct, quit: AtomicBool::new(false) }
    }

    /// Whether the page asked the server to stop.
    pub fn quit_requested(&self) -> bool {
        self.quit.load(Ordering::SeqCst)
    }

    /// The session, also after a panic elsewhere: its state is replaced whole, never half-updated.
    fn session(&self) -> MutexGuard<'_, Session> {
        self.session.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn respond(&self, request: &Request) -> Reply {
        let path = request.url.split(['?', '#']).next().unwrap_or_default();
        let post = request.method == "POST";
        if post && !request.content_type.is_some_and(|c| c.trim_start().starts_with("application/json")) {
            // Also keeps other web pages from posting here: a cross-site JSON post needs a preflight.
            return Reply::error(415, "POST bodies must be application/json");
        }
        match (request.method, path) {
            ("GET" | "HEAD", "/") => Reply::bytes(200, "text/html; charset=utf-8", INDEX_HTML),
            ("GET" | "HEAD", "/app.js") => Reply::bytes(200, "text/javascript; charset=utf-8", APP_JS),
            ("GET" | "HEAD", "/style.css") => Reply::bytes(200, "text/css; charset=utf-8", STYLE_CSS),
            ("GET" | "HEAD", "/api/session") => Reply::json(200, &self.view()),
            ("GET" | "HEAD", "/video") => self.video(request.range),
            ("GET" | "HEAD", p) if p.starts_with("/media/") => self.image(&p["/media/".len()..]),
            ("POST", "/api/media") => {
                self.post(request.body, |s, b: MediaBody| s.set_media(b.image_size, b.frame_count))
            }
            ("POST", "/api/frame") => self.post(request.body, |s, b: FrameBody| s.set_frame(b.frame, b.joints)),
            ("POST", "/api/reconstruct") => self.reconstruct(),
            ("POST", "/api/quit") => {
                self.quit.store(true, Ordering::SeqCst);
                Reply::json(200, &json!({ "quit": true }))
            }
            (
                _,
                "/" | "/app.js" | "/style.css" | "/api/session" | "/video" | "/api/media" | "/api/frame"
                | "/api/reconstruct" | "/api/quit",
            ) => Reply::error(405, format!("{} is not allowed on {path}", request.method)),
            _ => Reply::error(404, format!("no such page: {path}")),
        }
    }

    /// Everything the page needs: source, selection, skeleton, saved joints, and the ffmpeg hint
    /// to show if the browser cannot decode the video after all.
    fn view(&self) -> Value {
        let session = self.session();
        let selection = session.selection();
        let saved: Vec<Value> =
            session.touched().map(|(frame, joints)| json!({ "frame": frame, "joints": joints })).collect();
        let segments: Vec<Value> = Segment::ALL
            .iter()
            .map(|s| {
                let (a, b) = s.endpoints();
                json!([endpoint_joints(a), endpoint_joints(b)])
            })
            .collect();
        json!({
            "kind": if self.source.is_video() { "video" } else { "images" },
            "source": self.source.path().display().to_string(),
            "output": session.output().display().to_string(),
            "every": selection.every,
            "fps": selection.fps,
            "frame_count": session.frame_count(),
            "image_size": session.image_size(),
            "joints": Joint::ALL.iter().map(|j| j.name()).collect::<Vec<_>>(),
            "segments": segments,
            "frames": session.frame_numbers(),
            "saved": saved,
            "hint": self.source.is_video().then(|| crate::conversion_hint(self.source.path())),
        })
    }

    fn image(&self, number: &str) -> Reply {
        // Only a plain decimal index names a file: no path ever comes from the URL.
        let index = number.parse::<u64>().ok().filter(|_| number.bytes().all(|b| b.is_ascii_digit()));
        let Some((path, mime)) = index.and_then(|i| self.source.image(i)) else {
            return Reply::error(404, format!("no image {number:?}"));
        };
        match std::fs::metadata(path) {
            Ok(meta) => Reply {
                status: 200,
                content_type: mime,
                headers: Vec::new(),
                body: Body::File { path: path.to_path_buf(), start: 0, len: meta.len() },
            },
            Err(e) => Reply::error(500, format!("{}: {e}", path.display())),
        }
    }

    fn video(&self, range: Option<&str>) -> Reply {
        let Source::Video { path, mime } = &self.source else { return Reply::error(404, "the source is not a video") };
        let len = match std::fs::metadata(path) {
            Ok(meta) => meta.len(),
            Err(e) => return Reply::error(500, format!("{}: {e}", path.display())),
        };
        let accept = ("Accept-Ranges", "bytes".to_string());
        match parse_range(range, len) {
            Ok(None) => Reply {
                status: 200,
                content_type: mime,
                headers: vec![accept],
                body: Body::File { path: path.clone(), start: 0, len },
            },
            Ok(Some((start, end))) => Reply {
                status: 206,
                content_type: mime,
                headers: vec![accept, ("Content-Range", format!("bytes {start}-{end}/{len}"))],
                body: Body::File { path: path.clone(), start, len: end - start + 1 },
            },
            Err(()) => {
                let mut reply = Reply::error(416, format!("range {range:?} is outside the {len}-byte video"));
                reply.headers = vec![accept, ("Content-Range", format!("bytes */{len}"))];
                reply
            }
        }
    }

    /// Parses a JSON body, applies it to the session and saves both files before answering, so
    /// that the page's "saved" means on disk. Answers with the new view.
    fn post<B: for<'de> Deserialize<'de>>(
        &self,
        body: &[u8],
        apply: impl FnOnce(&mut Session, B) -> Result<(), String>,
    ) -> Reply {
        let parsed = match serde_json::from_slice::<B>(body) {
            Ok(b) => b,
            Err(e) => return Reply::error(400, format!("bad request body: {e}")),
        };
        {
            let mut session = self.session();
            if let Err(message) = apply(&mut session, parsed) {
                return Reply::error(400, message);
            }
            if let Err(e) = session.save() {
                eprintln!("annotate: error: {e}");
                return Reply::error(500, format!("not saved: {e}"));
            }
        }
        Reply::json(200, &self.view())
    }

    fn reconstruct(&self) -> Reply {
        // Copy the annotations out: saves go on while the reconstruction runs.
        let Some(document) = self.session().to_pose2d() else {
            return Reply::error(400, "no frame has all 12 joints decided yet");
        };
        match (self.reconstruct)(&document) {
            Ok(poses) => {
                let mut bytes = Vec::new();
                match poses.write_json(&mut bytes) {
                    Ok(()) => Reply::bytes(200, "application/json", bytes),
                    Err(e) => Reply::error(500, e),
                }
            }
            Err(message) => Reply::error(422, message),
        }
    }
}

/// The listening socket on 127.0.0.1.
pub struct Listener {
    server: tiny_http::Server,
    port: u16,
}

impl Listener {
    /// Port 0 picks a free port.
    pub fn bind(port: u16) -> std::io::Result<Listener> {
        let server = tiny_http::Server::http(("127.0.0.1", port)).map_err(std::io::Error::other)?;
        let port =
            server.server_addr().to_ip().map(|a| a.port()).ok_or_else(|| std::io::Error::other("not an IP socket"))?;
        Ok(Listener { server, port })
    }

    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/", self.port)
    }
}

fn header<'a>(request: &'a tiny_http::Request, name: &'static str) -> Option<&'a str> {
    request.headers().iter().find(|h| h.field.equiv(name)).map(|h| h.value.as_str())
}

/// Reads the body, at most [`MAX_BODY_BYTES`]; `None` when it is longer.
fn read_body(request: &mut tiny_http::Request) -> Option<Vec<u8>> {
    if request.body_length().is_some_and(|n| n > MAX_BODY_BYTES) {
        return None;
    }
    let mut body = Vec::new();
    request.as_reader().take(MAX_BODY_BYTES as u64 + 1).read_to_end(&mut body).ok()?;
    (body.len() <= MAX_BODY_BYTES).then_some(body)
}

fn handle(app: &App, mut request: tiny_http::Request) {
    let reply = match read_body(&mut request) {
        None => Reply::error(413, format!("request bodies are limited to {MAX_BODY_BYTES} bytes")),
        Some(body) => {
            let method = request.method().as_str().to_string();
            app.respond(&Request {
                method: &method,
                url: request.url(),
                range: header(&request, "Range"),
                content_type: header(&request, "Content-Type"),
                body: &body,
            })
        }
    };
    let mut headers = vec![
        tiny_http::Header::from_bytes("Content-Type", reply.content_type).expect("static header"),
        tiny_http::Header::from_bytes("Cache-Control", "no-store").expect("static header"),
    ];
    headers.extend(reply.headers.iter().filter_map(|(k, v)| tiny_http::Header::from_bytes(*k, v.as_bytes()).ok()));
    let status = tiny_http::StatusCode(reply.status);
    // A failed write means the browser went away (e.g. it cancelled a video range): nothing to do.
    let _ = match reply.body {
        Body::Bytes(bytes) => {
            let len = bytes.len();
            request.respond(tiny_http::Response::new(status, headers, std::io::Cursor::new(bytes), Some(len), None))
        }
        Body::File { path, start, len } => match std::fs::File::open(&path)
            .and_then(|mut f| f.seek(SeekFrom::Start(start)).map(|_| f))
        {
            Ok(file) => request.respond(tiny_http::Response::new(
                status,
                headers,
                file.take(len),
                usize::try_from(len).ok(),
                None,
            )),
            Err(e) => request
                .respond(tiny_http::Response::from_string(format!("{}: {e}", path.display())).with_status_code(500)),
        },
    };
}

/// Serves `app` until the page posts `/api/quit` (or the process is interrupted: every change is
/// already on disk).
pub fn serve(listener: Listener, app: &App) {
    let server = &listener.server;
    std::thread::scope(|scope| {
        for _ in 0..THREADS {
            scope.spawn(move || {
                while !app.quit_requested() {
                    match server.recv_timeout(Duration::from_millis(100)) {
                        Ok(Some(request)) => handle(app, request),
                        Ok(None) => {}
                        Err(e) => {
                            eprintln!("annotate: error: {e}");
                            return;
                        }
                    }
                }
            });
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_match_rfc_9110_examples() {
        let r = |h: &str, len| parse_range(Some(h), len);
        assert_eq!(r("bytes=0-499", 10_000), Ok(Some((0, 499))));
        assert_eq!(r("bytes=500-999", 10_000), Ok(Some((500, 999))));
        assert_eq!(r("bytes=-500", 10_000), Ok(Some((9500, 9999))));
        assert_eq!(r("bytes=9500-", 10_000), Ok(Some((9500, 9999))));
        assert_eq!(r("bytes=0-", 1), Ok(Some((0, 0))));
        assert_eq!(r("bytes=5-100", 10), Ok(Some((5, 9))), "the end is clipped to the file");
        assert_eq!(r("bytes=-20", 10), Ok(Some((0, 9))));
        assert_eq!(r("bytes=10-", 10), Err(()));
        assert_eq!(r("bytes=-0", 10), Err(()));
        assert_eq!(r("bytes=0-", 0), Err(()));
        for ignored in ["bytes=0-1,3-4", "items=0-1", "bytes=x-3", "bytes=5-2", "bytes=-", "bytes="] {
            assert_eq!(r(ignored, 10), Ok(None), "{ignored}");
        }
        assert_eq!(parse_range(None, 10), Ok(None));
    }
}
