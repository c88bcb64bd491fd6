//! Any bytes as the body of annotate's `POST /api/media` (first byte odd) or `POST /api/frame`,
//! on an image folder's session (second bit clear) or a video's: an error is the expected answer,
//! never a panic, and what a session accepts is written as a pose2d that the reader accepts back.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use pointlight_annotate::{Change, Session};
use pointlight_skeleton::pose2d::Document;

#[path = "common/annotate.rs"]
mod common;

/// One session on images and one on a 100-frame video, made once in a kept temporary folder.
fn sessions() -> &'static [Session; 2] {
    static SESSIONS: OnceLock<[Session; 2]> = OnceLock::new();
    SESSIONS.get_or_init(|| {
        let (dir, images, video) = common::sources();
        let mut on_video = Session::open(&video, &dir.join("video.pose2d.json"), None, Some(30.0)).unwrap();
        on_video.set_media([640.0, 480.0], Some(100)).unwrap();
        [Session::open(&images, &dir.join("images.pose2d.json"), None, None).unwrap(), on_video]
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&route, body)) = data.split_first() else { return };
    let mut session = sessions()[usize::from(route & 2 != 0)].clone();
    let change = if route & 1 == 1 { Change::media_from_json(body) } else { Change::frame_from_json(body) };
    if change.and_then(|c| session.apply(c)).is_err() {
        return;
    }
    let Some(doc) = session.to_pose2d() else { return };
    let mut out = Vec::new();
    doc.write_json(&mut out).expect("a session's pose2d can be written");
    let again = Document::from_json_str(std::str::from_utf8(&out).expect("UTF-8"), "posted.pose2d.json".as_ref())
        .expect("what the page may post, the pose2d reader accepts");
    assert_eq!(again, doc);
});
