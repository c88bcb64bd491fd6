//! The HTTP side: routes as a pure function of a request ([`App::respond`], unit-tested without
//! sockets), and a small HTTP/1.1 server on std's sockets that serves them on 127.0.0.1
//! ([`serve`]): one thread per connection (at most [`CONNECTIONS`]), one request per connection,
//! which must arrive whole within [`READ_TIMEOUT`], so that a stalled client holds only its own
//! connection, and only that long.
//!
//! Routes: `GET /` `/app.js` `/style.css` (embedded assets), `GET /api/session` (the page's view),
//! `GET /media/<n>` (image n of the folder: only listed files are reachable, by number),
//! `GET /video` (the video file, with Range), `POST /api/media` (picture size and video frame
//! count as the page measured them), `POST /api/frame` (one frame's 12 joints: saved at once),
//! `POST /api/depth-sign` (fix or release one segment's depth sign in one frame: saved at once),
//! `POST /api/reconstruct` (3D poses of the complete frames, pose3d JSON), `POST /api/quit`.
//!
//! Other sites' pages are kept out, as Jupyter does: every request must name this server in its
//! `Host` (`127.0.0.1:<port>` or `localhost:<port>`; a page whose name was rebound to 127.0.0.1
//! sends its own name), and every write (any method but GET and HEAD) must carry the session's
//! random token, which only the page served here holds, and no `Origin` but this server's.

use crate::session::{Change, Progress, Session};
use crate::Source;
use pointlight_skeleton::pose2d;
use pointlight_skeleton::{pose3d, Endpoint, Joint, Segment};
use rand::RngCore;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::fs::File;
use std::io::{self, BufWriter, Read, Seek, SeekFrom, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Largest request body accepted: one frame's joints take well under 1 kB.
pub const MAX_BODY_BYTES: usize = 64 * 1024;

/// How long a client may take to send its whole request, head and body.
pub const READ_TIMEOUT: Duration = Duration::from_secs(10);

/// How long one write of an answer may wait for the client to take it (e.g. a paused video).
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(30);

/// Connections served at once, a thread each; more wait in the listening socket's queue.
pub const CONNECTIONS: usize = 128;
/// How long every slot may stay taken before the oldest connection is shut to make room.
pub const SHED_AFTER: Duration = Duration::from_secs(1);

/// Largest request head (request line and headers) accepted, and most headers.
const MAX_HEAD_BYTES: usize = 16 * 1024;
const MAX_HEADERS: usize = 64;

/// The request header that carries the session's token on every write.
pub const TOKEN_HEADER: &str = "X-Pointlight-Token";

/// Where the page's HTML takes the token.
const TOKEN_SLOT: &str = "{{token}}";

const INDEX_HTML: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const STYLE_CSS: &str = include_str!("../assets/style.css");

/// "Reconstruct now": the complete frames in, 3D poses or a message for the page out.
pub type Reconstructor = dyn Fn(&pose2d::Document) -> Result<pose3d::Document, String> + Send + Sync;

/// One request as the routes see it: the method, the target and the headers they read.
#[derive(Clone, Copy, Debug)]
pub struct Request<'a> {
    /// HTTP method, as sent.
    pub method: &'a str,
    /// Path and optional query, as sent.
    pub url: &'a str,
    /// The `Host` header: requests addressed elsewhere are refused.
    pub host: Option<&'a str>,
    /// The `Origin` header: writes from another origin are refused.
    pub origin: Option<&'a str>,
    /// The [`TOKEN_HEADER`] header.
    pub token: Option<&'a str>,
    /// The `Range` header, for seeking in a video.
    pub range: Option<&'a str>,
    /// The `Content-Type` header of a write.
    pub content_type: Option<&'a str>,
    /// The request body, read whole.
    pub body: &'a [u8],
}

/// What a reply carries.
#[derive(Debug)]
pub enum Body {
    /// Bytes made in memory (the page, JSON).
    Bytes(Vec<u8>),
    /// `len` bytes of an open file from `start` (a whole image, or a range of the video).
    File {
        /// The file, opened inside the source.
        file: File,
        /// First byte sent.
        start: u64,
        /// Bytes sent.
        len: u64,
    },
}

/// A route's answer, before it is written to the socket.
#[derive(Debug)]
pub struct Reply {
    /// HTTP status code.
    pub status: u16,
    /// The `Content-Type` header.
    pub content_type: &'static str,
    /// Further headers (e.g. `Content-Range`).
    pub headers: Vec<(&'static str, String)>,
    /// The body.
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

/// The state behind the routes: the source, the session (one lock: saves are serialised), the
/// reconstruction to run on request, and what tells this server's page from others.
pub struct App {
    source: Source,
    session: Mutex<Session>,
    reconstruct: Box<Reconstructor>,
    quit: AtomicBool,
    /// The port served on: the one `Host` and `Origin` may name.
    port: u16,
    /// Random per session, put in the page (never in a URL), required on every write.
    token: String,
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

/// Equal secrets, compared in a time that does not tell where a guess first goes wrong.
fn same_secret(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0, |d, (x, y)| d | (x ^ y)) == 0
}

impl App {
    /// The routes for a server on 127.0.0.1:`port`, with a new token.
    pub fn new(source: Source, session: Session, reconstruct: Box<Reconstructor>, port: u16) -> App {
        let mut secret = [0u8; 32];
        rand::rngs::OsRng.fill_bytes(&mut secret);
        let token = secret.iter().map(|b| format!("{b:02x}")).collect();
        App { source, session: Mutex::new(session), reconstruct, quit: AtomicBool::new(false), port, token }
    }

    /// The session's token, which the page sends in [`TOKEN_HEADER`].
    pub fn token(&self) -> &str {
        &self.token
    }

    /// Whether `authority` (`host[:port]`) is this server: 127.0.0.1 or localhost at its port.
    fn is_own(&self, authority: &str) -> bool {
        let (host, port) = match authority.rsplit_once(':') {
            Some((host, port)) => (host, port.parse::<u16>().ok()),
            None => (authority, Some(80)),
        };
        port == Some(self.port) && (host == "127.0.0.1" || host.eq_ignore_ascii_case("localhost"))
    }

    /// Why this request may not be answered, if it may not: another site's page, or a write
    /// without the page's token.
    fn refusal(&self, request: &Request) -> Option<String> {
        let own = format!("http://127.0.0.1:{}/", self.port);
        if !request.host.is_some_and(|h| self.is_own(h)) {
            return Some(format!("Host {:?} is not this server; open {own}", request.host.unwrap_or_default()));
        }
        if matches!(request.method, "GET" | "HEAD") {
            return None;
        }
        if let Some(origin) = request.origin.filter(|o| !o.strip_prefix("http://").is_some_and(|a| self.is_own(a))) {
            return Some(format!("a write from {origin:?} is refused: only the page of {own} writes here"));
        }
        if !request.token.is_some_and(|t| same_secret(t.as_bytes(), self.token.as_bytes())) {
            return Some(format!("a write needs this session's {TOKEN_HEADER}, which the page of {own} sends"));
        }
        None
    }

    /// Whether the page asked the server to stop.
    /// How far the session is now, for the summary printed when the server stops.
    pub fn progress(&self) -> Progress {
        self.session().progress()
    }

    /// Whether the page asked the server to stop.
    pub fn quit_requested(&self) -> bool {
        self.quit.load(Ordering::SeqCst)
    }

    /// The session, also after a panic elsewhere: its state is replaced whole, never half-updated.
    fn session(&self) -> MutexGuard<'_, Session> {
        self.session.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The reply to `request`: refused (host, token) or routed.
    pub fn respond(&self, request: &Request) -> Reply {
        if let Some(reason) = self.refusal(request) {
            return Reply::error(403, reason);
        }
        let path = request.url.split(['?', '#']).next().unwrap_or_default();
        let post = request.method == "POST";
        if post && !request.content_type.is_some_and(|c| c.trim_start().starts_with("application/json")) {
            // Also keeps other web pages from posting here: a cross-site JSON post needs a preflight.
            return Reply::error(415, "POST bodies must be application/json");
        }
        match (request.method, path) {
            ("GET" | "HEAD", "/") => {
                Reply::bytes(200, "text/html; charset=utf-8", INDEX_HTML.replace(TOKEN_SLOT, &self.token))
            }
            ("GET" | "HEAD", "/app.js") => Reply::bytes(200, "text/javascript; charset=utf-8", APP_JS),
            ("GET" | "HEAD", "/style.css") => Reply::bytes(200, "text/css; charset=utf-8", STYLE_CSS),
            ("GET" | "HEAD", "/api/session") => Reply::json(200, &self.view()),
            ("GET" | "HEAD", "/video") => self.video(request.range),
            ("GET" | "HEAD", p) if p.starts_with("/media/") => self.image(&p["/media/".len()..]),
            ("POST", "/api/media") => self.post(Change::media_from_json(request.body)),
            ("POST", "/api/frame") => self.post(Change::frame_from_json(request.body)),
            ("POST", "/api/depth-sign") => self.post(Change::depth_sign_from_json(request.body)),
            ("POST", "/api/reconstruct") => self.reconstruct(),
            ("POST", "/api/quit") => {
                self.quit.store(true, Ordering::SeqCst);
                Reply::json(200, &json!({ "quit": true }))
            }
            (
                _,
                "/" | "/app.js" | "/style.css" | "/api/session" | "/video" | "/api/media" | "/api/frame"
                | "/api/depth-sign" | "/api/reconstruct" | "/api/quit",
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
        let depth_signs: Vec<Value> = session
            .depth_signs()
            .map(|(frame, signs)| json!({ "frame": frame, "signs": pose2d::SignsByName(*signs) }))
            .collect();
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
            "segment_names": Segment::ALL.iter().map(|s| s.name()).collect::<Vec<_>>(),
            "depth_signs": depth_signs,
            "frames": session.frame_numbers(),
            "saved": saved,
            "hint": self.source.is_video().then(|| crate::conversion_hint(self.source.path())),
        })
    }

    fn image(&self, number: &str) -> Reply {
        // Only a plain decimal index names a file: no path ever comes from the URL.
        let index = number.parse::<u64>().ok().filter(|_| number.bytes().all(|b| b.is_ascii_digit()));
        let (Some(opened), Some((_, mime))) =
            (index.and_then(|i| self.source.open_image(i)), index.and_then(|i| self.source.image(i)))
        else {
            return Reply::error(404, format!("no image {number:?}"));
        };
        match opened.and_then(|file| Ok((file.metadata()?.len(), file))) {
            Ok((len, file)) => {
                Reply { status: 200, content_type: mime, headers: Vec::new(), body: Body::File { file, start: 0, len } }
            }
            Err(e) if e.kind() == io::ErrorKind::PermissionDenied => Reply::error(403, format!("image {number}: {e}")),
            Err(e) => Reply::error(500, format!("image {number}: {e}")),
        }
    }

    fn video(&self, range: Option<&str>) -> Reply {
        let Source::Video { path, mime } = &self.source else { return Reply::error(404, "the source is not a video") };
        let (file, len) = match File::open(path).and_then(|file| Ok((file.metadata()?.len(), file))) {
            Ok((len, file)) => (file, len),
            Err(e) => return Reply::error(500, format!("{}: {e}", path.display())),
        };
        let accept = ("Accept-Ranges", "bytes".to_string());
        match parse_range(range, len) {
            Ok(None) => Reply {
                status: 200,
                content_type: mime,
                headers: vec![accept],
                body: Body::File { file, start: 0, len },
            },
            Ok(Some((start, end))) => Reply {
                status: 206,
                content_type: mime,
                headers: vec![accept, ("Content-Range", format!("bytes {start}-{end}/{len}"))],
                body: Body::File { file, start, len: end - start + 1 },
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
    fn post(&self, change: Result<Change, String>) -> Reply {
        {
            let mut session = self.session();
            if let Err(message) = change.and_then(|change| session.apply(change)) {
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
    socket: TcpListener,
    port: u16,
    read_timeout: Duration,
    write_timeout: Duration,
}

impl Listener {
    /// Port 0 picks a free port.
    pub fn bind(port: u16) -> io::Result<Listener> {
        let socket = TcpListener::bind(("127.0.0.1", port))?;
        let port = socket.local_addr()?.port();
        Ok(Listener { socket, port, read_timeout: READ_TIMEOUT, write_timeout: WRITE_TIMEOUT })
    }

    /// Another time than [`READ_TIMEOUT`] for a request to arrive.
    pub fn with_read_timeout(self, read_timeout: Duration) -> Listener {
        Listener { read_timeout, ..self }
    }

    /// The same listener with another limit on writing a whole answer (tests shorten it).
    pub fn with_write_timeout(self, write_timeout: Duration) -> Listener {
        Listener { write_timeout, ..self }
    }

    /// The port the server listens on, on 127.0.0.1.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// The page's address, to open in a browser.
    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/", self.port)
    }
}

/// A request as read from the socket.
struct Incoming {
    method: String,
    url: String,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Incoming {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers.iter().find(|(n, _)| n.eq_ignore_ascii_case(name)).map(|(_, v)| v.as_str())
    }

    fn request(&self) -> Request<'_> {
        Request {
            method: &self.method,
            url: &self.url,
            host: self.header("Host"),
            origin: self.header("Origin"),
            token: self.header(TOKEN_HEADER),
            range: self.header("Range"),
            content_type: self.header("Content-Type"),
            body: &self.body,
        }
    }
}

/// Why no request came: the client left (nothing to answer), or what to answer instead.
enum Unread {
    Gone,
    Refused(u16, String),
}

/// Reads more of the request into `buf`, waiting no later than `deadline`.
fn read_more(stream: &mut TcpStream, buf: &mut Vec<u8>, deadline: Instant) -> Result<(), Unread> {
    let late = || Unread::Refused(408, "the request did not arrive in time".into());
    let left = deadline.saturating_duration_since(Instant::now());
    if left.is_zero() {
        return Err(late());
    }
    stream.set_read_timeout(Some(left)).map_err(|_| Unread::Gone)?;
    let mut chunk = [0; 8192];
    match stream.read(&mut chunk) {
        Ok(0) => Err(Unread::Gone),
        Ok(n) => {
            buf.extend_from_slice(&chunk[..n]);
            Ok(())
        }
        Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => Err(late()),
        Err(e) if e.kind() == io::ErrorKind::Interrupted => Ok(()),
        Err(_) => Err(Unread::Gone),
    }
}

/// Reads one request, head and body, by `deadline`.
fn read_request(stream: &mut TcpStream, deadline: Instant) -> Result<Incoming, Unread> {
    let refuse = |status, message: &str| Unread::Refused(status, message.to_string());
    let mut buf = Vec::with_capacity(4096);
    let (mut incoming, head_len) = loop {
        read_more(stream, &mut buf, deadline)?;
        let mut headers = [httparse::EMPTY_HEADER; MAX_HEADERS];
        let mut head = httparse::Request::new(&mut headers);
        match head.parse(&buf) {
            Ok(httparse::Status::Complete(len)) => {
                let headers = head
                    .headers
                    .iter()
                    .map(|h| Some((h.name.to_string(), std::str::from_utf8(h.value).ok()?.trim().to_string())))
                    .collect::<Option<Vec<_>>>()
                    .ok_or_else(|| refuse(400, "a header value is not text"))?;
                let (method, url) = (head.method.unwrap_or_default(), head.path.unwrap_or_default());
                break (Incoming { method: method.into(), url: url.into(), headers, body: Vec::new() }, len);
            }
            Ok(httparse::Status::Partial) if buf.len() < MAX_HEAD_BYTES => {}
            Ok(httparse::Status::Partial) | Err(httparse::Error::TooManyHeaders) => {
                return Err(refuse(431, "the request head is too large"))
            }
            Err(e) => return Err(Unread::Refused(400, format!("not an HTTP request: {e}"))),
        }
    };
    for name in ["Host", "Origin", TOKEN_HEADER, "Content-Length", "Content-Type", "Range"] {
        if incoming.headers.iter().filter(|(n, _)| n.eq_ignore_ascii_case(name)).count() > 1 {
            return Err(Unread::Refused(400, format!("{name} is given twice")));
        }
    }
    if incoming.header("Transfer-Encoding").is_some() {
        return Err(refuse(501, "request bodies must come with a Content-Length"));
    }
    let length = match incoming.header("Content-Length").map(str::parse::<usize>) {
        None => 0,
        Some(Ok(n)) if n <= MAX_BODY_BYTES => n,
        Some(Ok(_)) => {
            return Err(Unread::Refused(413, format!("request bodies are limited to {MAX_BODY_BYTES} bytes")))
        }
        Some(Err(_)) => return Err(refuse(400, "Content-Length is not a number")),
    };
    if length > buf.len() - head_len
        && incoming.header("Expect").is_some_and(|e| e.eq_ignore_ascii_case("100-continue"))
    {
        stream.write_all(b"HTTP/1.1 100 Continue\r\n\r\n").map_err(|_| Unread::Gone)?;
    }
    let mut body = buf.split_off(head_len);
    while body.len() < length {
        read_more(stream, &mut body, deadline)?;
    }
    body.truncate(length);
    incoming.body = body;
    Ok(incoming)
}

fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        206 => "Partial Content",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        413 => "Content Too Large",
        415 => "Unsupported Media Type",
        416 => "Range Not Satisfiable",
        422 => "Unprocessable Content",
        431 => "Request Header Fields Too Large",
        501 => "Not Implemented",
        _ => "Internal Server Error",
    }
}

/// A stream whose writes must all end by `end`: each waits at most until then, so a client that
/// reads a little at a time cannot stretch one answer past [`WRITE_TIMEOUT`].
struct Deadline<'a> {
    stream: &'a mut TcpStream,
    end: Instant,
}

impl Write for Deadline<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let left = self.end.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(io::Error::new(io::ErrorKind::TimedOut, "the answer took longer than the write limit"));
        }
        self.stream.set_write_timeout(Some(left))?;
        self.stream.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.stream.flush()
    }
}

/// Writes the answer, every header and `Content-Length`, then the body unless `head_only`.
fn write_reply(stream: &mut impl Write, reply: Reply, head_only: bool) -> io::Result<()> {
    let len = match &reply.body {
        Body::Bytes(bytes) => bytes.len() as u64,
        Body::File { len, .. } => *len,
    };
    // Other sites' pages may not embed the frames (an <img> or <video> pointing here) either, nor
    // load an answer as another type than it is.
    let mut head = format!(
        "HTTP/1.1 {} {}\r\nContent-Type: {}\r\nContent-Length: {len}\r\nCache-Control: no-store\r\n\
         Cross-Origin-Resource-Policy: same-origin\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n",
        reply.status,
        reason(reply.status),
        reply.content_type
    );
    for (name, value) in &reply.headers {
        head.push_str(&format!("{name}: {value}\r\n"));
    }
    head.push_str("\r\n");
    let mut out = BufWriter::new(stream);
    out.write_all(head.as_bytes())?;
    if !head_only {
        match reply.body {
            Body::Bytes(bytes) => out.write_all(&bytes)?,
            Body::File { mut file, start, len } => {
                file.seek(SeekFrom::Start(start))?;
                io::copy(&mut file.take(len), &mut out)?;
            }
        }
    }
    out.flush()
}

/// Serves one request on `stream`, then closes it: after the answer, what the client still sends
/// (a refused body) is read and dropped for a moment, since closing with unread data would reset
/// the connection before the client has read the answer.
fn connection(app: &App, mut stream: TcpStream, read_timeout: Duration, write_timeout: Duration) {
    let (reply, head_only) = match read_request(&mut stream, Instant::now() + read_timeout) {
        Ok(incoming) => (app.respond(&incoming.request()), incoming.method == "HEAD"),
        Err(Unread::Gone) => return,
        Err(Unread::Refused(status, message)) => (Reply::error(status, message), false),
    };
    // A failed write means the client went away (e.g. it cancelled a video range), or read too
    // slowly to take the whole answer within WRITE_TIMEOUT: nothing to do.
    let _ = write_reply(&mut Deadline { stream: &mut stream, end: Instant::now() + write_timeout }, reply, head_only);
    let _ = stream.shutdown(Shutdown::Write);
    let _ = stream.set_read_timeout(Some(Duration::from_millis(500)));
    let mut sink = [0; 8192];
    let mut left = 4 * MAX_BODY_BYTES;
    while let Ok(n @ 1..) = stream.read(&mut sink) {
        left = left.saturating_sub(n);
        if left == 0 {
            break;
        }
    }
}

/// The connections being served, by number: counted against [`CONNECTIONS`], and shut when the
/// page quits, so that no client can hold the server up.
#[derive(Default)]
struct Open {
    streams: Mutex<HashMap<u64, TcpStream>>,
    freed: Condvar,
}

impl Open {
    fn streams(&self) -> MutexGuard<'_, HashMap<u64, TcpStream>> {
        self.streams.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits for a free slot; when every slot stays taken for [`SHED_AFTER`], the oldest
    /// connection is shut to make room, so that stalled clients cannot keep the page's own
    /// requests waiting round after round.
    fn wait_for_room(&self) {
        let mut streams = self.streams();
        while streams.len() >= CONNECTIONS {
            let (guard, waited) = self.freed.wait_timeout(streams, SHED_AFTER).unwrap_or_else(|e| e.into_inner());
            streams = guard;
            if waited.timed_out() && streams.len() >= CONNECTIONS {
                if let Some(oldest) = streams.keys().min().copied() {
                    if let Some(stream) = streams.remove(&oldest) {
                        let _ = stream.shutdown(Shutdown::Both);
                    }
                }
            }
        }
    }

    fn close(&self, id: u64) {
        self.streams().remove(&id);
        self.freed.notify_one();
    }

    fn shut_all(&self) {
        for stream in self.streams().values() {
            let _ = stream.shutdown(Shutdown::Both);
        }
    }
}

/// Serves `app` until the page posts `/api/quit` (or the process is interrupted: every change is
/// already on disk).
pub fn serve(listener: Listener, app: &App) {
    let open = Open::default();
    std::thread::scope(|scope| {
        for id in 0u64.. {
            open.wait_for_room();
            let accepted = listener.socket.accept().and_then(|(stream, _)| Ok((stream.try_clone()?, stream)));
            if app.quit_requested() {
                break;
            }
            let (handle, stream) = match accepted {
                Ok(pair) => pair,
                Err(e) => {
                    eprintln!("annotate: error: {e}");
                    std::thread::sleep(Duration::from_millis(100));
                    continue;
                }
            };
            open.streams().insert(id, handle);
            let (open, listener) = (&open, &listener);
            let served = std::thread::Builder::new().spawn_scoped(scope, move || {
                connection(app, stream, listener.read_timeout, listener.write_timeout);
                open.close(id);
                if app.quit_requested() {
                    open.shut_all();
                    // Wakes the accept above, which then stops.
                    let _ = TcpStream::connect(("127.0.0.1", listener.port));
                }
            });
            if let Err(e) = served {
                eprintln!("annotate: error: no thread for a connection: {e}");
                open.close(id);
            }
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
