//! The server over real sockets: assets, images by number only, video ranges, bounded and
//! checked request bodies, saving on every post, "reconstruct now", bad requests, and quit; and
//! what keeps others out: links out of the image folder, other sites' Host and Origin, writes
//! without the page's token, clients that stall.

use pointlight_annotate::{serve, sidecar_path, App, Listener, Session, Source, MAX_BODY_BYTES, TOKEN_HEADER};
use pointlight_skeleton::pose2d;
use pointlight_skeleton::{pose3d, Pose};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

struct Reply {
    status: u16,
    head: String,
    body: Vec<u8>,
}

impl Reply {
    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
}

/// A client of one server: its address and the token its page holds.
struct Client {
    addr: String,
    token: String,
}

impl Client {
    /// Sends raw bytes and reads the whole answer (the server closes after it).
    fn send(&self, raw: &[u8]) -> Reply {
        let mut stream = TcpStream::connect(&self.addr).unwrap();
        stream.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        stream.write_all(raw).unwrap();
        let mut bytes = Vec::new();
        stream.read_to_end(&mut bytes).unwrap();
        let split = bytes.windows(4).position(|w| w == b"\r\n\r\n").expect("a header block");
        let head = String::from_utf8(bytes[..split].to_vec()).unwrap();
        let status = head.split(' ').nth(1).unwrap().parse().unwrap();
        Reply { status, head, body: bytes[split + 4..].to_vec() }
    }

    fn get(&self, path: &str, extra: &str) -> Reply {
        self.send(format!("GET {path} HTTP/1.1\r\nHost: {}\r\n{extra}Connection: close\r\n\r\n", self.addr).as_bytes())
    }

    /// A post as the page makes it, with the token; `extra` headers may add others.
    fn post_with(&self, path: &str, content_type: &str, extra: &str, body: &str) -> Reply {
        let raw = format!(
            "POST {path} HTTP/1.1\r\nHost: {}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n{extra}Connection: close\r\n\r\n{body}",
            self.addr,
            body.len()
        );
        self.send(raw.as_bytes())
    }

    fn post(&self, path: &str, content_type: &str, body: &str) -> Reply {
        self.post_with(path, content_type, &format!("{TOKEN_HEADER}: {}\r\n", self.token), body)
    }
}

/// A stand-in for the lifting pipeline: each complete frame's clicks at z = 0, in metres.
fn flat(annotations: &pose2d::Document) -> Result<pose3d::Document, String> {
    let frames = annotations
        .frames
        .iter()
        .map(|f| {
            let points = f.complete().ok_or(format!("frame {}: a joint is missing", f.frame))?;
            let pose = Pose { points: points.map(|[u, v]| [u / 100.0, -v / 100.0, 0.0]) };
            Ok(pose3d::Frame { frame: f.frame, pose, extra: Default::default() })
        })
        .collect::<Result<_, String>>()?;
    Ok(pose3d::Document { fps: annotations.fps.unwrap_or(30.0), frames, extra: Default::default() })
}

/// Runs `test` against a server on `source`, then asks it to quit and checks that it stops.
fn with_server(source: &Path, output: &Path, test: impl FnOnce(&Client)) {
    with_listener(Listener::bind(0).unwrap(), source, output, test)
}

fn with_listener(listener: Listener, source: &Path, output: &Path, test: impl FnOnce(&Client)) {
    let source = Source::open(source).unwrap();
    let session = Session::open(&source, output, None, None).unwrap();
    let app = App::new(source, session, Box::new(flat), listener.port());
    let client = Client { addr: format!("127.0.0.1:{}", listener.port()), token: app.token().to_string() };
    std::thread::scope(|scope| {
        let server = scope.spawn(|| serve(listener, &app));
        test(&client);
        assert_eq!(client.post("/api/quit", "application/json", "{}").status, 200);
        server.join().unwrap();
    });
}

fn joints_json(clicked: usize) -> String {
    let states: Vec<String> = (0..12)
        .map(|j| if j < clicked { format!("[{}.5, {}]", 10 + j, 20 + 2 * j) } else { "\"pending\"".into() })
        .collect();
    format!("[{}]", states.join(","))
}

/// `frames/` with f0.png to f2.png ("image 0" ...), and `secret.png` beside it.
fn image_folder(dir: &Path) -> PathBuf {
    let frames = dir.join("frames");
    std::fs::create_dir(&frames).unwrap();
    for i in 0..3 {
        std::fs::write(frames.join(format!("f{i}.png")), format!("image {i}")).unwrap();
    }
    std::fs::write(dir.join("secret.png"), "secret").unwrap();
    frames
}

fn frame_json(n: u64, clicked: usize) -> String {
    format!("{{\"frame\": {n}, \"joints\": {}}}", joints_json(clicked))
}

#[test]
fn image_folder_routes_saving_and_bad_requests() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    let output = dir.path().join("out.pose2d.json");
    with_server(&frames, &output, |c| {
        let page = c.get("/", "");
        assert_eq!(page.status, 200);
        assert!(page.head.contains("text/html") && page.text().contains("/app.js"));
        assert!(page.text().contains(&format!("content=\"{}\"", c.token)), "the page holds the token");
        let script = c.get("/app.js", "").text();
        assert!(script.contains("/api/frame") && script.contains(TOKEN_HEADER));
        assert!(c.get("/style.css", "").head.contains("text/css"));

        let image = c.get("/media/1", "");
        assert_eq!((image.status, image.text().as_str()), (200, "image 1"));
        assert!(image.head.contains("image/png"));
        assert!(image.head.contains("Cross-Origin-Resource-Policy: same-origin"), "not embeddable elsewhere");
        for bad in [
            "/media/3",
            "/media/-1",
            "/media/+1",
            "/media/1x",
            "/media/",
            "/media/../secret.png",
            "/media/..%2fsecret.png",
            "/media/%2e%2e/secret.png",
            "/media/0/../../secret.png",
            "/../secret.png",
            "/secret.png",
            "/frames/f0.png",
            "/video",
        ] {
            let reply = c.get(bad, "");
            assert_eq!(reply.status, 404, "{bad}");
            let error: serde_json::Value = serde_json::from_slice(&reply.body).unwrap();
            assert!(error["error"].is_string(), "{bad}: {}", reply.text());
        }

        let view: serde_json::Value = serde_json::from_str(&c.get("/api/session", "").text()).unwrap();
        assert_eq!((view["kind"].as_str(), view["frames"].as_array().unwrap().len()), (Some("images"), 3));
        assert_eq!(view["segments"].as_array().unwrap().len(), 11);
        assert_eq!(view["segments"][10], serde_json::json!([[6, 7], [0, 1]]), "torso: mid-hip to mid-shoulder");

        // Bad bodies never change the files.
        let frame = frame_json;
        assert_eq!(c.post("/api/frame", "text/plain", &frame(0, 12)).status, 415);
        assert_eq!(c.post("/api/frame", "application/json", "{\"frame\": 0").status, 400);
        let unknown = c.post("/api/frame", "application/json", &frame(7, 12));
        assert_eq!(unknown.status, 400);
        assert!(unknown.text().contains("frame 7 is not"), "{}", unknown.text());
        let word = c.post("/api/frame", "application/json", &frame(0, 12).replacen("[10.5, 20]", "\"gone\"", 1));
        assert!(word.status == 400 && word.text().contains("gone"), "{}", word.text());
        let big =
            format!("{{\"frame\": 0, \"joints\": {}, \"pad\": \"{}\"}}", joints_json(12), "x".repeat(MAX_BODY_BYTES));
        assert_eq!(c.post("/api/frame", "application/json", &big).status, 413);
        assert_eq!(c.get("/api/frame", "").status, 405);
        assert_eq!(c.get("/nothing", "").status, 404);
        assert_eq!(c.send(b"NONSENSE\r\n\r\n").status / 100, 4);
        assert!(!output.exists() && !sidecar_path(&output).exists());
        let none = c.post("/api/reconstruct", "application/json", "{}");
        assert!(none.status == 400 && none.text().contains("no frame has all 12"), "{}", none.text());

        // Good posts are on disk when the answer comes.
        let media = c.post("/api/media", "application/json", "{\"image_size\": [160, 120], \"frame_count\": null}");
        assert_eq!(media.status, 200, "{}", media.text());
        assert_eq!(c.post("/api/frame", "application/json", &frame(1, 12)).status, 200);
        assert_eq!(c.post("/api/frame", "application/json", &frame(2, 4)).status, 200);
        let doc = pose2d::Document::read(&output).unwrap();
        assert_eq!((doc.image_size, doc.frames.len(), doc.frames[0].frame), (Some([160.0, 120.0]), 1, 1));
        assert_eq!(doc.frames[0].complete().unwrap()[3], [13.5, 26.0]);
        let sidecar = std::fs::read_to_string(sidecar_path(&output)).unwrap();
        assert!(sidecar.contains("\"frame\": 2") && sidecar.contains("\"pending\""), "{sidecar}");

        let poses = c.post("/api/reconstruct", "application/json", "{}");
        assert_eq!(poses.status, 200, "{}", poses.text());
        let poses = pose3d::Document::from_json_str(&poses.text(), Path::new("reply")).unwrap();
        assert_eq!(poses.frames.len(), 1);
        assert_eq!(poses.frames[0].pose.points[3], [0.135, -0.26, 0.0]);
    });
}

#[test]
fn video_is_served_with_ranges() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("clip.webm");
    let bytes: Vec<u8> = (0..1000u32).map(|i| (i % 251) as u8).collect();
    std::fs::write(&clip, &bytes).unwrap();
    with_server(&clip, &dir.path().join("v.pose2d.json"), |c| {
        let whole = c.get("/video", "");
        assert_eq!((whole.status, whole.body.as_slice()), (200, bytes.as_slice()));
        assert!(whole.head.contains("video/webm") && whole.head.contains("Accept-Ranges: bytes"), "{}", whole.head);
        let part = c.get("/video", "Range: bytes=100-199\r\n");
        assert_eq!((part.status, part.body.as_slice()), (206, &bytes[100..200]));
        assert!(part.head.contains("Content-Range: bytes 100-199/1000"), "{}", part.head);
        let tail = c.get("/video", "Range: bytes=-10\r\n");
        assert_eq!((tail.status, tail.body.as_slice()), (206, &bytes[990..]));
        let open = c.get("/video", "Range: bytes=995-\r\n");
        assert_eq!(open.body.as_slice(), &bytes[995..]);
        let outside = c.get("/video", "Range: bytes=1000-\r\n");
        assert_eq!(outside.status, 416);
        assert!(outside.head.contains("Content-Range: bytes */1000"), "{}", outside.head);
        assert_eq!(c.get("/media/0", "").status, 404);

        let view: serde_json::Value = serde_json::from_str(&c.get("/api/session", "").text()).unwrap();
        assert_eq!((view["kind"].as_str(), view["fps"].as_f64()), (Some("video"), Some(10.0)));
        assert!(view["hint"].as_str().unwrap().contains("ffmpeg -i"));
        assert!(view["frames"].as_array().unwrap().is_empty());
        let media = c.post("/api/media", "application/json", "{\"image_size\": [64, 48], \"frame_count\": 4}");
        let view: serde_json::Value = serde_json::from_str(&media.text()).unwrap();
        assert_eq!(view["frames"], serde_json::json!([0, 1, 2, 3]));
    });
}

/// The case: `f1.png -> /etc/passwd`, made while the server runs (one present at the start
/// stops it: `Source::open`). Not followed, wherever it points.
#[test]
fn links_in_the_image_folder_are_not_followed() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    with_server(&frames, &dir.path().join("out.pose2d.json"), |c| {
        assert_eq!(c.get("/media/1", "").text(), "image 1");
        for target in [Path::new("/etc/passwd"), &dir.path().join("secret.png"), &frames.join("f0.png")] {
            std::fs::remove_file(frames.join("f1.png")).unwrap();
            std::os::unix::fs::symlink(target, frames.join("f1.png")).unwrap();
            let reply = c.get("/media/1", "");
            assert_eq!(reply.status, 403, "{}: {}", target.display(), reply.text());
            assert!(!reply.text().contains("root:") && !reply.text().contains("secret"), "{}", reply.text());
        }
        assert_eq!(c.get("/media/2", "").text(), "image 2");
    });
}

/// A page of another site whose name now resolves to 127.0.0.1 sends its own name as Host: it
/// reads nothing (no paths, no frames) and writes nothing.
#[test]
fn requests_naming_another_host_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    let output = dir.path().join("out.pose2d.json");
    with_server(&frames, &output, |c| {
        let port = c.addr.rsplit(':').next().unwrap();
        let ask = |request: String| c.send(request.as_bytes());
        for host in [
            format!("evil.example:{port}"),
            format!("127.0.0.1:{}", port.parse::<u16>().unwrap() ^ 1),
            format!("127.0.0.2:{port}"),
            format!("[::1]:{port}"),
            format!("localhost.evil.example:{port}"),
            "localhost".to_string(),
        ] {
            for path in ["/api/session", "/", "/media/0"] {
                let reply = ask(format!("GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"));
                assert_eq!(reply.status, 403, "{host} {path}");
                assert!(!reply.text().contains("frames") && !reply.text().contains("image 0"), "{}", reply.text());
            }
            let body = frame_json(0, 12);
            let write = format!(
                "POST /api/frame HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n{TOKEN_HEADER}: {}\r\nContent-Length: {}\r\n\r\n{body}",
                c.token,
                body.len()
            );
            assert_eq!(ask(write).status, 403, "{host}");
        }
        assert_eq!(ask("GET /api/session HTTP/1.0\r\n\r\n".into()).status, 403, "no Host");
        let twice = format!("GET /api/session HTTP/1.1\r\nHost: {}\r\nHost: evil.example\r\n\r\n", c.addr);
        assert_eq!(ask(twice).status, 400);
        for host in [format!("localhost:{port}"), format!("LocalHost:{port}"), c.addr.clone()] {
            let reply = ask(format!("GET /api/session HTTP/1.1\r\nHost: {host}\r\n\r\n"));
            assert_eq!(reply.status, 200, "{host}");
        }
        assert!(!output.exists());
    });
}

/// Every write needs the page's token, and no Origin but this server's.
#[test]
fn writes_need_the_token_and_the_servers_own_origin() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    let output = dir.path().join("out.pose2d.json");
    with_server(&frames, &output, |c| {
        let port = c.addr.rsplit(':').next().unwrap();
        let frame = frame_json(1, 12);
        let token = |t: &str| format!("{TOKEN_HEADER}: {t}\r\n");
        let mut wrong = c.token.clone().into_bytes();
        wrong[17] = if wrong[17] == b'0' { b'1' } else { b'0' };
        let wrong = String::from_utf8(wrong).unwrap();
        for extra in [
            String::new(),
            token(""),
            token(&wrong),
            token(&c.token[..32]),
            format!("{}{}", token(&c.token), "Origin: http://evil.example\r\n"),
            format!("{}Origin: http://127.0.0.1:{port}.evil.example\r\n", token(&c.token)),
            format!("{}Origin: https://127.0.0.1:{port}\r\n", token(&c.token)),
            format!("{}Origin: null\r\n", token(&c.token)),
        ] {
            for path in ["/api/frame", "/api/media", "/api/quit", "/api/reconstruct"] {
                let reply = c.post_with(path, "application/json", &extra, &frame);
                assert_eq!(reply.status, 403, "{path} with {extra:?}: {}", reply.text());
            }
        }
        assert!(!output.exists() && !sidecar_path(&output).exists(), "nothing was written");
        assert_eq!(c.get("/api/session", "").status, 200, "and the server did not quit");
        for origin in [format!("http://127.0.0.1:{port}"), format!("http://localhost:{port}")] {
            let reply = c.post_with(
                "/api/frame",
                "application/json",
                &format!("{}Origin: {origin}\r\n", token(&c.token)),
                &frame,
            );
            assert_eq!(reply.status, 200, "{origin}: {}", reply.text());
        }
        assert_eq!(pose2d::Document::read(&output).unwrap().frames.len(), 1);
    });
}

/// Clients that connect and stall (silent, half a head, a head whose body never comes) hold
/// only their own connections: the page's request is answered at once, and Quit stops the
/// server without waiting for them.
#[test]
fn stalled_clients_do_not_starve_the_page() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    let mut stalled = Vec::new();
    let mut quit_at = None;
    with_server(&frames, &dir.path().join("out.pose2d.json"), |c| {
        for kind in 0..24 {
            let mut stream = TcpStream::connect(&c.addr).unwrap();
            let head = match kind % 3 {
                0 => String::new(),
                1 => format!("GET /api/session HTTP/1.1\r\nHost: {}\r\n", c.addr),
                _ => format!(
                    "POST /api/frame HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\n{TOKEN_HEADER}: {}\r\nContent-Length: 500\r\n\r\n{{",
                    c.addr, c.token
                ),
            };
            stream.write_all(head.as_bytes()).unwrap();
            stalled.push(stream);
        }
        std::thread::sleep(Duration::from_millis(200));
        let start = Instant::now();
        let reply = c.get("/api/session", "");
        assert_eq!(reply.status, 200);
        assert!(start.elapsed() < Duration::from_secs(2), "answered after {:?}", start.elapsed());
        quit_at = Some(Instant::now());
    });
    let stopped = quit_at.unwrap().elapsed();
    assert!(stopped < Duration::from_secs(3), "quit took {stopped:?} with {} stalled clients", stalled.len());
}

/// A request that does not arrive whole within the read timeout is answered 408 and closed.
#[test]
fn a_stalled_request_times_out() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    let listener = Listener::bind(0).unwrap().with_read_timeout(Duration::from_millis(300));
    with_listener(listener, &frames, &dir.path().join("out.pose2d.json"), |c| {
        let start = Instant::now();
        let mut stream = TcpStream::connect(&c.addr).unwrap();
        stream.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        stream.write_all(format!("GET /api/session HTTP/1.1\r\nHost: {}\r\n", c.addr).as_bytes()).unwrap();
        let mut answer = String::new();
        stream.read_to_string(&mut answer).unwrap();
        assert!(answer.starts_with("HTTP/1.1 408 "), "{answer}");
        assert!(start.elapsed() < Duration::from_secs(5), "{:?}", start.elapsed());
        assert_eq!(c.get("/api/session", "").status, 200);
    });
}

/// A client that reads an answer a little at a time is cut off at the limit on the whole answer
/// (the limit applied to each write call: 120 KB/s was still served after 45 s).
#[test]
fn a_slow_reader_is_cut_off_at_the_limit_on_the_whole_answer() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    // 32 MB: more than the socket buffers hold, so the server's writes wait on the reader.
    std::fs::write(frames.join("f1.png"), vec![7u8; 32 << 20]).unwrap();
    let listener = Listener::bind(0).unwrap().with_write_timeout(Duration::from_millis(800));
    with_listener(listener, &frames, &dir.path().join("out.pose2d.json"), |c| {
        let start = Instant::now();
        let mut stream = TcpStream::connect(&c.addr).unwrap();
        stream.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        stream.write_all(format!("GET /media/1 HTTP/1.1\r\nHost: {}\r\n\r\n", c.addr).as_bytes()).unwrap();
        let (mut got, mut chunk) = (0usize, vec![0u8; 64 << 10]);
        // About 1.3 MB/s: the whole image would take 25 s.
        loop {
            match stream.read(&mut chunk) {
                Ok(0) | Err(_) => break,
                Ok(n) => got += n,
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        assert!(got < 32 << 20, "the whole image was served ({got} bytes) in {:?}", start.elapsed());
        assert!(start.elapsed() < Duration::from_secs(15), "{:?}", start.elapsed());
        assert_eq!(c.get("/api/session", "").status, 200);
    });
}

/// With every connection slot held by a stalled client, the oldest is shut after a second to
/// make room: the page's request waited the whole read timeout, round after round.
#[test]
fn a_full_house_of_stalled_clients_sheds_the_oldest() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    with_server(&frames, &dir.path().join("out.pose2d.json"), |c| {
        let stalled: Vec<TcpStream> =
            (0..pointlight_annotate::CONNECTIONS).map(|_| TcpStream::connect(&c.addr).unwrap()).collect();
        std::thread::sleep(Duration::from_millis(200));
        let start = Instant::now();
        assert_eq!(c.get("/api/session", "").status, 200);
        assert!(start.elapsed() < Duration::from_secs(5), "answered after {:?}", start.elapsed());
        drop(stalled);
    });
}
