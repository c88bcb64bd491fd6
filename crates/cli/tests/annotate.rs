//! `reconstruct annotate` end to end: the real binary serves a generated image folder, headless
//! Chromium clicks through it (tests/e2e/annotate.mjs), and the files on disk are checked: the
//! clicked pixels, a joint marked not visible, a crash mid-frame, resuming, and "reconstruct now".
//!
//! The browser test skips without node, Chromium or tests/e2e/node_modules (`npm ci --prefix
//! tests/e2e`), unless POINTLIGHT_REQUIRE_BROWSER=1, when it fails instead.

use pointlight_skeleton::pose2d;
use pointlight_skeleton::pose3d;
use std::ffi::OsStr;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

#[path = "common/browser.rs"]
mod browser;
use browser::WORKSPACE;

const SIZE: (u32, u32) = (160, 120);

/// Image point j of frame f, as tests/e2e/annotate.mjs clicks it.
fn point(f: usize, j: usize) -> [f64; 2] {
    [20.0 + 10.0 * j as f64 + f as f64, 15.0 + 7.0 * j as f64 + 2.0 * f as f64]
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// An RGB PNG with stored (uncompressed) deflate blocks: enough for a browser to show.
fn write_png(path: &Path, (w, h): (u32, u32), pixel: impl Fn(u32, u32) -> [u8; 3]) {
    let mut raw = Vec::new();
    for y in 0..h {
        raw.push(0); // filter: none
        (0..w).for_each(|x| raw.extend(pixel(x, y)));
    }
    let mut zlib = vec![0x78, 0x01];
    let blocks: Vec<&[u8]> = raw.chunks(65_535).collect();
    for (i, block) in blocks.iter().enumerate() {
        zlib.push(u8::from(i + 1 == blocks.len()));
        let len = block.len() as u16;
        zlib.extend(len.to_le_bytes());
        zlib.extend((!len).to_le_bytes());
        zlib.extend(*block);
    }
    let (a, b) = raw
        .iter()
        .fold((1u32, 0u32), |(a, b), &x| ((a + u32::from(x)) % 65_521, (b + (a + u32::from(x)) % 65_521) % 65_521));
    zlib.extend(((b << 16) | a).to_be_bytes());
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8], data: &[u8]| {
        png.extend((data.len() as u32).to_be_bytes());
        let body: Vec<u8> = kind.iter().chain(data).copied().collect();
        png.extend(&body);
        png.extend(crc32(&body).to_be_bytes());
    };
    let mut header = Vec::new();
    header.extend(w.to_be_bytes());
    header.extend(h.to_be_bytes());
    header.extend([8, 2, 0, 0, 0]); // 8-bit RGB
    chunk(b"IHDR", &header);
    chunk(b"IDAT", &zlib);
    chunk(b"IEND", &[]);
    std::fs::write(path, png).unwrap();
}

/// Four dark frames with a frame-dependent tint and a light diagonal, unlike the page's markers.
fn image_folder(dir: &Path) -> PathBuf {
    let frames = dir.join("frames");
    std::fs::create_dir(&frames).unwrap();
    for f in 0..4u8 {
        write_png(&frames.join(format!("{f:05}.png")), SIZE, |x, y| {
            if x.abs_diff(y) < 2 {
                [200, 200, 200]
            } else {
                [30 + 20 * f, 40, 50]
            }
        });
    }
    frames
}

fn reconstruct() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reconstruct"))
}

/// The annotate server; killed (as a crash would) when dropped.
struct Server {
    child: Child,
    url: String,
}

impl Server {
    fn start(args: &[&Path]) -> Server {
        let mut child =
            reconstruct().arg("annotate").args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        let url = line.trim().to_string();
        assert!(url.starts_with("http://127.0.0.1:") && url.ends_with('/'), "first line of stdout: {line:?}");
        Server { child, url }
    }

    /// Waits for the server to stop by itself (the page's Quit, or a signal) with `code`; returns
    /// what it printed on stderr.
    fn wait_for_exit(self, code: i32) -> String {
        let (status, stderr) = self.wait();
        assert_eq!(status.code(), Some(code), "{stderr}");
        stderr
    }

    /// Waits for the server to be ended by `signal` (as Ctrl-C ends a process).
    fn wait_for_signal(self, signal: i32) -> String {
        let (status, stderr) = self.wait();
        assert_eq!(std::os::unix::process::ExitStatusExt::signal(&status), Some(signal), "{status:?}: {stderr}");
        stderr
    }

    fn wait(mut self) -> (std::process::ExitStatus, String) {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(20) {
            if let Some(status) = self.child.try_wait().unwrap() {
                let mut stderr = String::new();
                self.child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
                return (status, stderr);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("the server did not stop");
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Runs one phase of tests/e2e/annotate.mjs and returns what it printed. Its screenshots go to
/// $ANNOTATE_SHOTS (to look at), else to `dir`.
fn browse(url: &str, phase: &str, dir: &Path) -> String {
    browse_with(url, phase, &[], dir)
}

/// [`browse`] with the phase's own arguments after it.
fn browse_with(url: &str, phase: &str, extra: &[&OsStr], dir: &Path) -> String {
    let shots = std::env::var_os("ANNOTATE_SHOTS").map_or_else(|| dir.to_owned(), PathBuf::from);
    let out = Command::new("node")
        .arg(Path::new(WORKSPACE).join("tests/e2e/annotate.mjs"))
        .args([url, phase])
        .args(extra)
        .env("SCREENSHOT", dir.join(format!("{phase}-failure.png")))
        .env("SHOTS", shots)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "annotate.mjs {phase} failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

fn assert_near(got: [f64; 2], want: [f64; 2], what: &str) {
    assert!((got[0] - want[0]).abs() <= 1.0 && (got[1] - want[1]).abs() <= 1.0, "{what}: {got:?}, clicked {want:?}");
}

fn add(p: [f64; 2], du: f64, dv: f64) -> [f64; 2] {
    [p[0] + du, p[1] + dv]
}

#[test]
fn annotating_in_chromium_saves_every_click_resumes_and_reconstructs() {
    if !pointlight_testkit::browser() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    let output = dir.path().join("walk.pose2d.json");

    // Frames 0-2 complete, frame 3 half done; then the server is killed.
    let server = Server::start(&[&frames, Path::new("-o"), &output]);
    let printed = browse(&server.url, "first", dir.path());
    drop(server);
    let doc = pose2d::Document::read(&output).unwrap();
    // No --fps: the default is written, so that reconstruct does not assume another.
    assert_eq!((doc.image_size, doc.fps), (Some([160.0, 120.0]), Some(pointlight_annotate::DEFAULT_ANNOTATION_FPS)));
    assert_eq!(doc.frames.iter().map(|f| f.frame).collect::<Vec<_>>(), [0, 1, 2]);
    let uv = |f: usize, j: usize| doc.frames[f].points[j].expect("clicked").uv;
    assert_near(uv(0, 0), add(point(0, 0), 6.0, 4.0), "frame 0, dragged left shoulder");
    for j in 1..12 {
        assert_near(uv(0, j), point(0, j), &format!("frame 0, joint {j}"));
    }
    for f in [1, 2] {
        assert_eq!(doc.frames[f].points[5], None, "frame {f}: right wrist not visible");
        for j in (0..12).filter(|&j| j != 5) {
            let want = if f == 2 && j == 6 { add(point(1, 6), 5.0, 5.0) } else { point(1, j) };
            assert_near(uv(f, j), want, &format!("frame {f}, joint {j}"));
        }
    }
    let sidecar: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("walk.pose2d.json.session.json")).unwrap())
            .unwrap();
    let partial =
        sidecar["frames"].as_array().unwrap().iter().find(|f| f["frame"] == 3).expect("frame 3 in the sidecar");
    for j in 0..12 {
        let state = &partial["joints"][j];
        if j < 3 {
            assert_near([state[0].as_f64().unwrap(), state[1].as_f64().unwrap()], point(3, j), "frame 3, saved click");
        } else {
            assert_eq!(state, "pending", "frame 3, joint {j}");
        }
    }
    // Reconstruction of frames with a joint not visible: whatever lift says, the page shows it.
    let shown: serde_json::Value = serde_json::from_str(printed.lines().last().unwrap()).unwrap();
    let message = shown["message"].as_str().unwrap();
    match shown["reconstruct_status"].as_u64() {
        Some(200) => assert!(message.starts_with("3D of 3 complete frame"), "{message}"),
        _ => assert!(message.starts_with("Reconstruction failed: ") && message.len() > 30, "{message}"),
    }

    // Resumed on the same output: the page shows the saved points; frame 3 is finished; Quit.
    let server = Server::start(&[&frames, Path::new("-o"), &output]);
    browse(&server.url, "resume", dir.path());
    let stderr = server.wait_for_exit(0);
    assert!(stderr.contains("resuming: 3 complete, 1 half done"), "{stderr}");
    let next = format!("stopped; 4 complete frame(s) saved to {}\nnext: reconstruct {0} -o", output.display());
    assert!(stderr.contains(&next), "{stderr}");
    let doc = pose2d::Document::read(&output).unwrap();
    assert_eq!(doc.frames.len(), 4);
    let last = doc.frames[3].complete().expect("frame 3 complete");
    (0..12).for_each(|j| assert_near(last[j], point(3, j), &format!("frame 3, joint {j}")));
    let poses = dir.path().join("walk.pose3d.json");
    let run = Command::new(env!("CARGO_BIN_EXE_reconstruct")).arg(&output).arg("-o").arg(&poses).output().unwrap();
    let summary = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success() && summary.contains("4 frames at 10 fps (from the file)"), "{summary}");
    let poses = pose3d::Document::read(&poses).unwrap();
    assert_eq!((poses.fps, poses.extra["fps_source"].as_str()), (10.0, Some("file")));

    // Another output, every 2nd image at 25 fps: frame 0 clicked, then "reconstruct now".
    let second = dir.path().join("every2.pose2d.json");
    let server = Server::start(&[
        &frames,
        Path::new("-o"),
        &second,
        Path::new("--every"),
        Path::new("2"),
        Path::new("--fps"),
        Path::new("25"),
    ]);
    let printed = browse(&server.url, "reconstruct", dir.path());
    drop(server);
    let clicks = pose2d::Document::read(&second).unwrap();
    assert_eq!((clicks.fps, clicks.frames.len()), (Some(25.0), 1));
    let clicks = clicks.frames[0].complete().unwrap();
    let poses = pose3d::Document::from_json_str(&printed, Path::new("reply")).unwrap();
    assert_eq!((poses.fps, poses.frames.len(), poses.frames[0].frame), (25.0, 1, 0));
    // Orthographic camera: x = (u − u0) / s and y = −(v − v0) / s, with the image centre (80, 60),
    // for the mid-hip always, and for every joint when no segment had to be clamped (a clamped
    // segment keeps its length and leaves its click).
    let frame = &poses.frames[0];
    let points = frame.pose.points;
    let scale = frame.extra["scale"].as_f64().unwrap();
    assert!(scale > 0.0, "{scale}");
    let on_ray = |p: [f64; 3], click: [f64; 2], what: &str| {
        let expect = [(click[0] - 80.0) / scale, -(click[1] - 60.0) / scale];
        assert!((p[0] - expect[0]).abs() < 1e-6 && (p[1] - expect[1]).abs() < 1e-6, "{what}: {p:?} vs {expect:?}");
    };
    let mid = |a: [f64; 2], b: [f64; 2]| [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
    on_ray(frame.pose.mid_hip(), mid(clicks[6], clicks[7]), "mid-hip");
    if frame.extra["clamped"] == 0 {
        for j in 0..12 {
            on_ray(points[j], clicks[j], &format!("joint {j}"));
        }
    }
}

/// The committed 80×60 clip, 2 s at 10 fps, made by
/// `ffmpeg -f lavfi -i testsrc=size=80x60:rate=10:duration=2 -c:v libvpx -crf 40 -b:v 20k -g 10 testsrc.webm`.
const CLIP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/e2e/fixtures/testsrc.webm");

#[test]
fn a_webm_video_is_sampled_at_the_chosen_fps_and_an_undecodable_one_shows_the_ffmpeg_hint() {
    if !pointlight_testkit::browser() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let output = dir.path().join("clip.pose2d.json");
    let server = Server::start(&[Path::new(CLIP), Path::new("-o"), &output, Path::new("--fps"), Path::new("10")]);
    browse(&server.url, "video", dir.path());
    drop(server);
    let doc = pose2d::Document::read(&output).unwrap();
    assert_eq!(
        (doc.image_size, doc.fps, doc.frames.len(), doc.frames[0].frame),
        (Some([80.0, 60.0]), Some(10.0), 1, 0)
    );
    let clicks = doc.frames[0].complete().unwrap();
    (0..12).for_each(|j| assert_near(clicks[j], [8.0 + 6.0 * j as f64, 5.0 + 4.0 * j as f64], &format!("joint {j}")));

    let broken = dir.path().join("broken.webm");
    std::fs::write(&broken, b"not a video at all").unwrap();
    let server = Server::start(&[&broken, Path::new("-o"), &dir.path().join("broken.pose2d.json")]);
    browse(&server.url, "broken", dir.path());
}

#[test]
fn unplayable_videos_and_foreign_sessions_are_refused_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("clip.avi");
    std::fs::write(&clip, b"RIFF").unwrap();
    let out = reconstruct().args(["annotate", clip.to_str().unwrap(), "-o", "x.json"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("clip.avi") && stderr.contains("ffmpeg -i") && stderr.contains("reconstruct annotate frames/"),
        "{stderr}"
    );

    let frames = image_folder(dir.path());
    let output = dir.path().join("a.pose2d.json");
    std::fs::write(dir.path().join("a.pose2d.json.session.json"), "{\"version\": 1,").unwrap();
    let out = reconstruct().arg("annotate").arg(&frames).arg("-o").arg(&output).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("a.pose2d.json.session.json: line 1"), "{stderr}");
    assert!(out.stdout.is_empty(), "no server was started");
}

/// Found before the server starts, not at the first save: an output that cannot be written
/// (`/proc` takes no new files; a folder), and an image that is a link out of its folder.
#[test]
fn unwritable_outputs_and_linked_images_are_refused_at_the_start_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    let folder = dir.path().join("a-folder.json");
    std::fs::create_dir(&folder).unwrap();
    for output in [Path::new("/proc/x.json"), &folder] {
        let out = reconstruct().arg("annotate").arg(&frames).arg("-o").arg(output).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(&format!("{}: cannot be written", output.display())), "{stderr}");
        assert!(out.stdout.is_empty(), "no server was started");
    }
    // One of the images it shows.
    let image = frames.join("00001.png");
    let before = std::fs::read(&image).unwrap();
    let out = reconstruct().arg("annotate").arg(&frames).arg("-o").arg(&image).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("is the input"), "{stderr}");
    assert_eq!(std::fs::read(&image).unwrap(), before);

    std::fs::remove_file(frames.join("00002.png")).unwrap();
    std::os::unix::fs::symlink("/etc/passwd", frames.join("00002.png")).unwrap();
    let out = reconstruct().arg("annotate").arg(&frames).arg("-o").arg(dir.path().join("b.json")).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("00002.png: is a symbolic link to /etc/passwd"), "{stderr}");
    assert!(out.stdout.is_empty(), "no server was started");
}

#[test]
fn ctrl_c_still_stops_the_server_and_standard_output_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    let output = dir.path().join("walk.pose2d.json");
    // The binary handles SIGINT to remove temporary files; it must still end as Ctrl-C would.
    let mut server = Server::start(&[&frames, Path::new("-o"), &output]);
    let sent = Command::new("kill").args(["-INT", &server.child.id().to_string()]).status().unwrap();
    assert!(sent.success());
    let start = Instant::now();
    let status = loop {
        if let Some(status) = server.child.try_wait().unwrap() {
            break status;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "SIGINT did not stop the server");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(std::os::unix::process::ExitStatusExt::signal(&status), Some(2), "{status:?}");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["frames"], "nothing written, nothing left behind");

    let refused =
        reconstruct().arg("annotate").args([frames.as_os_str(), "-o".as_ref(), "-".as_ref()]).output().unwrap();
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("annotate saves to a file"), "{stderr}");
}

/// Ctrl-C (SIGINT) ends the server with the summary of what is saved and the next command, and a
/// restart first says how far the session is.
#[test]
fn ctrl_c_prints_what_was_saved_and_a_restart_says_how_far_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let frames = image_folder(dir.path());
    let output = dir.path().join("c.pose2d.json");
    let names: Vec<&str> = pointlight_skeleton::Joint::ALL.iter().map(|j| j.name()).collect();
    let clicked: Vec<serde_json::Value> = (0..12).map(|j| serde_json::json!(point(0, j))).collect();
    let mut half = vec![serde_json::json!("pending"); 12];
    half[0] = serde_json::json!({ "copied": point(1, 0) });
    let sidecar = serde_json::json!({
        "version": 1, "source": std::fs::canonicalize(&frames).unwrap(), "every": 1, "fps": null,
        "image_size": [160.0, 120.0], "frame_count": 4, "joints": names,
        "frames": [{ "frame": 0, "joints": clicked }, { "frame": 1, "joints": half }],
    });
    std::fs::write(dir.path().join("c.pose2d.json.session.json"), sidecar.to_string()).unwrap();

    let server = Server::start(&[&frames, Path::new("-o"), &output]);
    let killed = Command::new("kill").args(["-INT", &server.child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let stderr = server.wait_for_signal(2);
    assert!(stderr.contains("resuming: 1 complete, 1 half done"), "{stderr}");
    // The session had no rate (an earlier build's): the default is said, and written from now on.
    assert!(stderr.contains("frames at 10 fps, written into"), "{stderr}");
    let saved = format!(
        "stopped; 1 complete frame(s) saved to {}, 1 half done kept in {0}.session.json\nnext: reconstruct {0} -o {}",
        output.display(),
        output.with_file_name("c.pose3d.json").display()
    );
    assert!(stderr.contains(&saved), "{stderr}");
}

/// One request to the annotate server as the page makes it (`token` on writes): the answer's
/// status and body.
fn request(url: &str, method: &str, path: &str, token: &str, body: &str) -> (u16, String) {
    let addr = url.trim_start_matches("http://").trim_end_matches('/');
    let mut stream = std::net::TcpStream::connect(addr).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let raw = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n{}: {token}\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        pointlight_annotate::TOKEN_HEADER,
        body.len()
    );
    std::io::Write::write_all(&mut stream, raw.as_bytes()).unwrap();
    let mut answer = String::new();
    stream.read_to_string(&mut answer).unwrap();
    let (head, body) = answer.split_once("\r\n\r\n").expect("a header block");
    (head.split(' ').nth(1).unwrap().parse().unwrap(), body.to_string())
}

#[test]
fn reconstruct_now_gives_what_reconstruct_gives_on_the_same_clicks() {
    let dir = tempfile::tempdir().unwrap();
    let walk = pose2d::Document::read(&Path::new(WORKSPACE).join("tests/fixtures/pose2d/cmu-002-01-walk.pose2d.json"))
        .unwrap();
    let [w, h] = walk.image_size.unwrap();
    let frames = 10;
    let folder = dir.path().join("frames");
    std::fs::create_dir(&folder).unwrap();
    for f in 0..frames {
        write_png(&folder.join(format!("{f:03}.png")), (w as u32, h as u32), |_, _| [90, 90, 90]);
    }
    let output = dir.path().join("walk.pose2d.json");
    let server = Server::start(&[&folder, Path::new("-o"), &output, Path::new("--fps"), Path::new("30")]);
    let (status, page) = request(&server.url, "GET", "/", "", "");
    assert_eq!(status, 200);
    let token = page.split("name=\"pointlight-token\" content=\"").nth(1).unwrap().split('"').next().unwrap();
    let (status, body) = request(&server.url, "POST", "/api/media", token, &format!("{{\"image_size\": [{w}, {h}]}}"));
    assert_eq!(status, 200, "{body}");
    for (f, frame) in walk.frames.iter().take(frames).enumerate() {
        let joints: Vec<[f64; 2]> = frame.points.iter().map(|p| p.unwrap().uv).collect();
        let body = serde_json::json!({ "frame": f, "joints": joints }).to_string();
        let (status, reply) = request(&server.url, "POST", "/api/frame", token, &body);
        assert_eq!(status, 200, "{reply}");
    }
    let (status, printed) = request(&server.url, "POST", "/api/reconstruct", token, "{}");
    assert_eq!(status, 200, "{printed}");
    drop(server);
    let preview = pose3d::Document::from_json_str(&printed, Path::new("reply")).unwrap();

    let poses = dir.path().join("walk.pose3d.json");
    let run = reconstruct().arg(&output).arg("-o").arg(&poses).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let poses = pose3d::Document::read(&poses).unwrap();
    // One policy: the lengths measured on the clip, as reconstruct does by default, not the
    // model's mean body.
    assert_eq!(poses.extra["bone_lengths_source"], "estimated");
    assert_eq!(preview.extra["bone_lengths_source"], "estimated");
    assert_eq!(preview.extra["bone_lengths"], poses.extra["bone_lengths"]);
    assert_eq!(preview.frames.len(), frames);
    for (a, b) in preview.frames.iter().zip(&poses.frames) {
        assert_eq!(a.frame, b.frame);
        for (p, q) in a.pose.points.iter().zip(&b.pose.points) {
            assert!(p.iter().zip(q).all(|(x, y)| (x - y).abs() < 1e-9), "frame {}: {p:?} against {q:?}", a.frame);
        }
    }
}

/// The frames where the right thigh points the other way along the camera's axis than in the
/// fixture's truth (by more than 5 cm at the knee).
fn wrong_thigh_frames(poses: &pose3d::Document) -> Vec<u64> {
    let truth =
        pose3d::Document::read(&Path::new(WORKSPACE).join("tests/fixtures/pose3d/walk-wrong-thigh.truth.pose3d.json"))
            .unwrap();
    let dz = |f: &pose3d::Frame| f.pose.segment_vector(pointlight_skeleton::Segment::RightThigh)[2];
    truth
        .frames
        .iter()
        .zip(&poses.frames)
        .filter(|(t, p)| dz(t).abs() > 0.05 && dz(t) * dz(p) < 0.0)
        .map(|(t, _)| t.frame)
        .collect()
}

#[test]
fn one_click_on_a_wrong_thigh_in_the_3d_view_fixes_its_stretch_and_is_kept() {
    if !pointlight_testkit::browser() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let fixture = Path::new(WORKSPACE).join("tests/fixtures/pose2d/walk-wrong-thigh.pose2d.json");
    let clicks = pose2d::Document::read(&fixture).unwrap();
    let [w, h] = clicks.image_size.unwrap();
    let folder = dir.path().join("frames");
    std::fs::create_dir(&folder).unwrap();
    for f in 0..clicks.frames.len() {
        write_png(&folder.join(format!("{f:03}.png")), (w as u32, h as u32), |_, _| [90, 90, 90]);
    }
    // Resumed from the clicks alone: reconstruct's defaults get the thigh wrong in frames 2-8.
    let output = dir.path().join("walk.pose2d.json");
    std::fs::copy(&fixture, &output).unwrap();
    let poses = dir.path().join("walk.pose3d.json");
    let run = |expect: &str| {
        let out = reconstruct().arg(&output).arg("-o").arg(&poses).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success() && stderr.contains(expect), "{stderr}");
        pose3d::Document::read(&poses).unwrap()
    };
    assert_eq!(wrong_thigh_frames(&run("bone lengths")), [2, 3, 4, 5, 6, 7, 8]);

    let server = Server::start(&[&folder, Path::new("-o"), &output]);
    let printed = browse(&server.url, "flip", dir.path());
    let page: serde_json::Value = serde_json::from_str(printed.trim()).unwrap();
    let message = page["message"].as_str().unwrap();
    assert!(message.contains("Fixed: the right thigh points towards the camera in frame 3."), "{message}");
    // The stretch goes beyond the frames the truth's check counts (the thigh nearer the image plane).
    assert!(message.contains("the right thigh in frame(s) 0–9"), "{message}");
    assert_eq!(page["fixed"], "towards");
    let thigh = pointlight_skeleton::Segment::RightThigh.index();
    let changed: Vec<u64> =
        (0..11u64).filter(|f| page["before"][f.to_string()][thigh] != page["after"][f.to_string()][thigh]).collect();
    assert_eq!(changed, (0..10).collect::<Vec<_>>(), "{printed}");
    drop(server);

    // The flip is in the pose2d, for reconstruct, and in the sidecar, for a resumed session.
    let saved = pose2d::Document::read(&output).unwrap();
    for f in &saved.frames {
        let want = if f.frame == 3 { Some(pose2d::DepthSign::Towards) } else { None };
        assert_eq!(f.depth_signs[thigh], want, "frame {}", f.frame);
        assert_eq!(f.depth_signs.iter().flatten().count(), usize::from(f.frame == 3), "frame {}", f.frame);
    }
    assert_eq!(
        wrong_thigh_frames(&run("1 depth sign kept as the file's depth_signs fix them, in 1 frame")),
        [] as [u64; 0]
    );
    let server = Server::start(&[&folder, Path::new("-o"), &output]);
    let (status, view) = request(&server.url, "GET", "/api/session", "", "");
    assert_eq!(status, 200);
    let view: serde_json::Value = serde_json::from_str(&view).unwrap();
    assert_eq!(view["depth_signs"], serde_json::json!([{ "frame": 3, "signs": { "right_thigh": "towards" } }]));
}

#[test]
fn one_image_or_a_json_file_is_refused_saying_what_annotate_takes() {
    let dir = tempfile::tempdir().unwrap();
    let image = dir.path().join("frame.png");
    write_png(&image, SIZE, |_, _| [1, 2, 3]);
    let json = dir.path().join("clicks.json");
    std::fs::write(&json, "{}").unwrap();
    let output = dir.path().join("out.pose2d.json");
    for (source, says) in
        [(&image, "is one image; annotate takes a folder of images"), (&json, "is a JSON file, not a video")]
    {
        let run = reconstruct().arg("annotate").arg(source).arg("-o").arg(&output).output().unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(says) && !stderr.contains("ffmpeg"), "{stderr}");
        assert!(!output.exists());
    }
}

/// The shipped example's truth as a 100-frame clip (its 86 frames, then back 14), rendered by
/// scripts/render_figure.py through a pinhole at 960 × 540 (the camera of the detect fixture), and
/// its joints projected the same way: the pictures and where a careful annotator would click.
fn rendered_walk(dir: &Path) -> (PathBuf, Vec<[[f64; 2]; 12]>) {
    let truth = pose3d::Document::read(&Path::new(WORKSPACE).join("examples/walk.truth.pose3d.json")).unwrap();
    let order: Vec<usize> = (0..86).chain((71..85).rev()).collect();
    let poses: Vec<[[f64; 3]; 12]> = order.iter().map(|&i| truth.frames[i].pose.points).collect();
    let lowest = poses.iter().flat_map(|p| [p[10][1], p[11][1]]).fold(f64::INFINITY, f64::min);
    // Camera frame (y up, z towards the camera) to a z-up world, the lowest ankle 8 cm up.
    let world: Vec<Vec<[f64; 3]>> =
        poses.iter().map(|p| p.iter().map(|q| [q[0], -q[2], q[1] - lowest + 0.08]).collect()).collect();
    let (size, focal, eye, target) = ([960.0, 540.0], 1100.0, [-3.5, 3.5, 1.1], [0.0, 0.0, 0.9]);
    let scene = serde_json::json!({
        "width": size[0], "height": size[1],
        "camera": {"kind": "pinhole", "location": eye, "look_at": target, "focal_px": focal},
        "frames": world,
    });
    let scene_path = dir.join("scene.json");
    std::fs::write(&scene_path, scene.to_string()).unwrap();
    let frames = dir.join("frames");
    let out = Command::new("blender")
        .args(["-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "--python"])
        .arg(Path::new(WORKSPACE).join("scripts/render_figure.py"))
        .arg("--")
        .args([&scene_path, &frames])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Blender's camera tracks the target with its up towards +z.
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let unit = |a: [f64; 3]| {
        let n = dot(a, a).sqrt();
        a.map(|v| v / n)
    };
    let forward = unit(sub(target, eye));
    let right = unit(cross(forward, [0.0, 0.0, 1.0]));
    let up = cross(right, forward);
    let clicks = world
        .iter()
        .map(|p| {
            std::array::from_fn(|j| {
                let q = sub(p[j], eye);
                let z = dot(q, forward);
                [size[0] / 2.0 + focal * dot(q, right) / z, size[1] / 2.0 - focal * dot(q, up) / z]
            })
        })
        .collect();
    (frames, clicks)
}

/// The goal: a 100-frame clip annotated with the detector's help takes at most a quarter
/// of the 1,200 clicks of annotating from scratch. The user in the browser drags every detected
/// point more than 10 px (3 % of the figure's height) from the truth, clicks any joint not found,
/// and presses Enter on each frame; the file written then holds every joint within that of the
/// truth.
#[test]
fn detector_assisted_annotation_of_100_frames_needs_a_quarter_of_the_clicks() {
    if !pointlight_testkit::browser() || pointlight_testkit::blender().is_none() {
        return;
    }
    let Some(python) = pointlight_testkit::detector_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (frames, truth) = rendered_walk(dir.path());
    let truth_path = dir.path().join("truth.json");
    std::fs::write(&truth_path, serde_json::to_string(&truth).unwrap()).unwrap();
    let out = dir.path().join("clicks.pose2d.json");
    let fps = Path::new("30");
    let server = Server::start(&[
        &frames,
        Path::new("-o"),
        &out,
        Path::new("--fps"),
        fps,
        Path::new("--detect"),
        Path::new("--python"),
        &python,
    ]);
    let tolerance = 10.0;
    let printed = browse_with(&server.url, "detect", &[truth_path.as_os_str(), OsStr::new("10")], dir.path());
    let count: serde_json::Value = serde_json::from_str(printed.lines().last().unwrap()).unwrap();
    let used: u64 = ["drags", "clicks", "enters"].iter().map(|k| count[k].as_u64().unwrap()).sum();
    eprintln!("detector-assisted annotation of 100 frames: {count} = {used} of the 1200 clicks from scratch");
    assert!(used * 4 <= 1200, "{used} clicks and keys: {count}");
    drop(server);
    let written = pose2d::Document::read(&out).unwrap();
    assert_eq!(written.frames.len(), 100);
    for (frame, want) in written.frames.iter().zip(&truth) {
        for (p, q) in frame.points.iter().zip(want) {
            let p = p.expect("every joint placed").uv;
            assert!((p[0] - q[0]).hypot(p[1] - q[1]) <= tolerance + 1.5, "frame {}: {p:?} vs {q:?}", frame.frame);
        }
    }
}
