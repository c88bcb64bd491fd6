//! Click-to-annotate: a local web page on which the user clicks the 12 joints of each chosen
//! frame of a video or an image folder, saved continuously to a pose2d file.
//!
//! - [`Source`]: what is annotated (a video the browser decodes, or image files in name order).
//! - [`Selection`]: which frames (every n-th frame of the source; a video is sampled at `fps`).
//! - [`Session`]: each joint's state per frame (clicked, not visible, copied to confirm, pending), resumed from the
//!   session sidecar or the pose2d file, saved atomically after every change.
//! - [`App`] and [`serve`]: the HTTP routes and the server on 127.0.0.1 (assets embedded, no
//!   network; other sites' pages kept out by `Host`, `Origin` and a token), with "reconstruct
//!   now" through a caller-supplied [`Reconstructor`].
//!
//! Frame numbers: for an image folder, frame n is the n-th file in name order; for a video, frame
//! n is the picture at t = n / fps, fps being the sampling rate chosen on the command line (the
//! browser does not report a video's own frame rate), and pose2d's `fps` is that rate. The pose2d
//! always has an `fps` (an image folder's is the rate its pictures were taken at), defaulting to
//! [`DEFAULT_ANNOTATION_FPS`], so that `reconstruct` never assumes another.
#![warn(missing_docs)]

mod server;
mod session;
mod source;

/// A bad source, output or session sidecar: the shared input error, naming the file.
pub use pointlight_skeleton::InputError as AnnotateError;
pub use server::{
    serve, App, Body, Listener, Reconstructor, Reply, Request, CONNECTIONS, MAX_BODY_BYTES, READ_TIMEOUT, TOKEN_HEADER,
    WRITE_TIMEOUT,
};
pub use session::{
    sidecar_path, Change, FpsSource, FrameChange, JointState, MediaChange, Progress, Selection, Session,
    DEFAULT_ANNOTATION_FPS, SESSION_VERSION,
};
pub use source::{conversion_hint, Source};
