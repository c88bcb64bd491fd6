//! The server over real sockets: assets, images by number only, video ranges, bounded and
//! checked request bodies, saving on every post, "reconstruct now", bad requests, and quit.

use pointlight_annotate::{serve, sidecar_path, App, Listener, Session, Source, MAX_BODY_BYTES};
use pointlight_lift::pose2d;
use pointlight_skeleton::{pose3d, Pose};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;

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

/// Sends raw bytes and reads the whole answer (the request asks the server to close).
fn send(addr: &str, raw: &[u8]) -> Reply {
    let mut stream = TcpStream::connect(addr).unwrap();
    stream.write_all(raw).unwrap();
    let mut bytes = Vec::new();
    stream.read_to_end(&mut bytes).unwrap();
    let split = bytes.windows(4).position(|w| w == b"\r\n\r\n").expect("a header block");
    let head = String::from_utf8(bytes[..split].to_vec()).unwrap();
    let status = head.split(' ').nth(1).unwrap().parse().unwrap();
    Reply { status, head, body: bytes[split + 4..].to_vec() }
}

fn get(addr: &str, path: &str, extra: &str) -> Reply {
    send(addr, format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\n{extra}Connection: close\r\n\r\n").as_bytes())
}

fn post(addr: &str, path: &str, content_type: &str, body: &str) -> Reply {
    let raw = format!(
        "POST {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    send(addr, raw.as_bytes())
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
fn with_server(source: &Path, output: &Path, test: impl FnOnce(&str)) {
    let source = Source::open(source).unwrap();
    let session = Session::open(&source, output, None, None).unwrap();
    let app = App::new(source, session, Box::new(flat));
    let listener = Listener::bind(0).unwrap();
    let url = listener.url();
    let addr = url.trim_start_matches("http://").trim_end_matches('/').to_string();
    std::thread::scope(|scope| {
        let server = scope.spawn(|| serve(listener, &app));
        test(&addr);
        assert_eq!(post(&addr, "/api/quit", "application/json", "{}").status, 200);
        server.join().unwrap();
    });
}

fn joints_json(clicked: usize) -> String {
    let states: Vec<String> = (0..12)
        .map(|j| if j < clicked { format!("[{}.5, {}]", 10 + j, 20 + 2 * j) } else { "\"pending\"".into() })
        .collect();
    format!("[{}]", states.join(","))
}

#[test]
fn image_folder_routes_saving_and_bad_requests() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    std::fs::create_dir(&frames).unwrap();
    for i in 0..3 {
        std::fs::write(frames.join(format!("f{i}.png")), format!("image {i}")).unwrap();
    }
    std::fs::write(dir.path().join("secret.png"), "secret").unwrap();
    let output = dir.path().join("out.pose2d.json");
    with_server(&frames, &output, |addr| {
        let page = get(addr, "/", "");
        assert_eq!(page.status, 200);
        assert!(page.head.contains("text/html") && page.text().contains("/app.js"));
        assert!(get(addr, "/app.js", "").text().contains("/api/frame"));
        assert!(get(addr, "/style.css", "").head.contains("text/css"));

        let image = get(addr, "/media/1", "");
        assert_eq!((image.status, image.text().as_str()), (200, "image 1"));
        assert!(image.head.contains("image/png"));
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
            let reply = get(addr, bad, "");
            assert_eq!(reply.status, 404, "{bad}");
            let error: serde_json::Value = serde_json::from_slice(&reply.body).unwrap();
            assert!(error["error"].is_string(), "{bad}: {}", reply.text());
        }

        let view: serde_json::Value = serde_json::from_str(&get(addr, "/api/session", "").text()).unwrap();
        assert_eq!((view["kind"].as_str(), view["frames"].as_array().unwrap().len()), (Some("images"), 3));
        assert_eq!(view["segments"].as_array().unwrap().len(), 11);
        assert_eq!(view["segments"][10], serde_json::json!([[6, 7], [0, 1]]), "torso: mid-hip to mid-shoulder");

        // Bad bodies never change the files.
        let frame = |n: u64, clicked| format!("{{\"frame\": {n}, \"joints\": {}}}", joints_json(clicked));
        assert_eq!(post(addr, "/api/frame", "text/plain", &frame(0, 12)).status, 415);
        assert_eq!(post(addr, "/api/frame", "application/json", "{\"frame\": 0").status, 400);
        let unknown = post(addr, "/api/frame", "application/json", &frame(7, 12));
        assert_eq!(unknown.status, 400);
        assert!(unknown.text().contains("frame 7 is not"), "{}", unknown.text());
        let word = post(addr, "/api/frame", "application/json", &frame(0, 12).replacen("[10.5, 20]", "\"gone\"", 1));
        assert!(word.status == 400 && word.text().contains("gone"), "{}", word.text());
        let big =
            format!("{{\"frame\": 0, \"joints\": {}, \"pad\": \"{}\"}}", joints_json(12), "x".repeat(MAX_BODY_BYTES));
        assert_eq!(post(addr, "/api/frame", "application/json", &big).status, 413);
        assert_eq!(get(addr, "/api/frame", "").status, 405);
        assert_eq!(get(addr, "/nothing", "").status, 404);
        assert_eq!(send(addr, b"NONSENSE\r\n\r\n").status / 100, 4);
        assert!(!output.exists() && !sidecar_path(&output).exists());
        let none = post(addr, "/api/reconstruct", "application/json", "{}");
        assert!(none.status == 400 && none.text().contains("no frame has all 12"), "{}", none.text());

        // Good posts are on disk when the answer comes.
        let media = post(addr, "/api/media", "application/json", "{\"image_size\": [160, 120], \"frame_count\": null}");
        assert_eq!(media.status, 200, "{}", media.text());
        assert_eq!(post(addr, "/api/frame", "application/json", &frame(1, 12)).status, 200);
        assert_eq!(post(addr, "/api/frame", "application/json", &frame(2, 4)).status, 200);
        let doc = pose2d::Document::read(&output).unwrap();
        assert_eq!((doc.image_size, doc.frames.len(), doc.frames[0].frame), (Some([160.0, 120.0]), 1, 1));
        assert_eq!(doc.frames[0].complete().unwrap()[3], [13.5, 26.0]);
        let sidecar = std::fs::read_to_string(sidecar_path(&output)).unwrap();
        assert!(sidecar.contains("\"frame\": 2") && sidecar.contains("\"pending\""), "{sidecar}");

        let poses = post(addr, "/api/reconstruct", "application/json", "{}");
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
    with_server(&clip, &dir.path().join("v.pose2d.json"), |addr| {
        let whole = get(addr, "/video", "");
        assert_eq!((whole.status, whole.body.as_slice()), (200, bytes.as_slice()));
        assert!(whole.head.contains("video/webm") && whole.head.contains("Accept-Ranges: bytes"), "{}", whole.head);
        let part = get(addr, "/video", "Range: bytes=100-199\r\n");
        assert_eq!((part.status, part.body.as_slice()), (206, &bytes[100..200]));
        assert!(part.head.contains("Content-Range: bytes 100-199/1000"), "{}", part.head);
        let tail = get(addr, "/video", "Range: bytes=-10\r\n");
        assert_eq!((tail.status, tail.body.as_slice()), (206, &bytes[990..]));
        let open = get(addr, "/video", "Range: bytes=995-\r\n");
        assert_eq!(open.body.as_slice(), &bytes[995..]);
        let outside = get(addr, "/video", "Range: bytes=1000-\r\n");
        assert_eq!(outside.status, 416);
        assert!(outside.head.contains("Content-Range: bytes */1000"), "{}", outside.head);
        assert_eq!(get(addr, "/media/0", "").status, 404);

        let view: serde_json::Value = serde_json::from_str(&get(addr, "/api/session", "").text()).unwrap();
        assert_eq!((view["kind"].as_str(), view["fps"].as_f64()), (Some("video"), Some(10.0)));
        assert!(view["hint"].as_str().unwrap().contains("ffmpeg -i"));
        assert!(view["frames"].as_array().unwrap().is_empty());
        let media = post(addr, "/api/media", "application/json", "{\"image_size\": [64, 48], \"frame_count\": 4}");
        let view: serde_json::Value = serde_json::from_str(&media.text()).unwrap();
        assert_eq!(view["frames"], serde_json::json!([0, 1, 2, 3]));
    });
}
