//! `reconstruct annotate`: the click-to-annotate page for a video or an image folder, served on
//! 127.0.0.1 until Ctrl-C or the page's Quit; "reconstruct now" uses the same prior and defaults
//! as `reconstruct`. Either way it ends by printing what was saved and the command to run next.

use crate::{reconstruct, refuse_overwriting, refuse_stdout, Failure};
use pointlight_annotate::{
    serve, sidecar_path, App, FpsSource, Listener, Progress, Session, Source, DEFAULT_ANNOTATION_FPS,
};
use pointlight_lift::{Lengths, Options, Request};
use pointlight_prior::Prior;
use pointlight_skeleton::{pose2d, pose3d};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
#[command(
    version,
    about = "Click the 12 joints on video frames or images in a local web page; saved as pose2d after every click"
)]
pub struct Args {
    /// A video browsers play (.mp4, .m4v, .webm, .ogv) or a folder of .png/.jpg/.jpeg images
    /// (frame n = the n-th file in name order).
    pub source: PathBuf,
    /// The pose2d file written after every change and resumed from; half-done frames are kept
    /// in OUTPUT.session.json.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Annotate every N-th frame [default: the resumed session's, else 1].
    #[arg(long, value_name = "N")]
    pub every: Option<u64>,
    /// Video: the sampling rate, frame n being the picture at t = n / F. Images: the rate they were
    /// taken at. Written as the pose2d fps [default: the resumed session's, else 10].
    #[arg(long, value_name = "F")]
    pub fps: Option<f64>,
    /// Port on 127.0.0.1 (0: any free port). The address is printed as the first line of stdout.
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Prior model for "reconstruct now" [default: the released model built into this binary].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Fill every frame not yet touched with MediaPipe Pose's points (as `reconstruct detect`
    /// finds them) to confirm: Enter keeps a frame's points, a drag corrects one; points the
    /// detector is unsure of are drawn in orange.
    #[arg(long)]
    pub detect: bool,
    /// With --detect: the Python interpreter that has the `mediapipe` package.
    #[arg(long, default_value = "python3", requires = "detect")]
    pub python: PathBuf,
    /// With --detect: follow the person at this pixel (x,y) where they first appear, as
    /// `reconstruct detect --person` does.
    #[arg(long, value_name = "X,Y", value_parser = crate::detect::parse_pixel, requires = "detect")]
    pub person: Option<[f64; 2]>,
}

/// Runs the detector on `source` and fills the session's untouched frames with its points. A
/// video's detections are matched to the session's frames by time (frame n is at n / fps).
fn prefill(source: &Source, session: &mut Session, python: &Path, person: Option<[f64; 2]>) -> Result<usize, Failure> {
    let frames = match source {
        Source::Video { path, .. } => pointlight_detect::Frames::Video(path.clone()),
        Source::Images { files, .. } => pointlight_detect::Frames::Images(files.clone()),
    };
    let request = pointlight_detect::Request {
        input: source.path().to_path_buf(),
        frames,
        every: 1,
        python: python.to_path_buf(),
        min_confidence: 0.0,
        fps: None,
        person,
    };
    let document = crate::detect::detect_showing_progress(&request, false)?.document;
    let per_frame = match (source.is_video(), document.fps) {
        (true, Some(video_fps)) => video_fps / session.selection().fps,
        _ => 1.0,
    };
    let by_index: Vec<_> = document.frames.iter().map(|f| f.points).collect();
    let at_time = (0u64..)
        .map(|n| (n, (n as f64 * per_frame).round()))
        .take_while(|(_, k)| *k < by_index.len() as f64)
        .map(|(n, k)| (n, by_index[k as usize]));
    Ok(session.prefill(at_time))
}

pub fn run(args: Args) -> Result<(), Failure> {
    refuse_stdout("-o", &args.output, "annotate saves to a file and resumes from it")?;
    refuse_overwriting(&args.output, &[&args.source])?;
    let source = Source::open(&args.source)?;
    let images: Vec<&std::path::Path> =
        (0..source.frame_count().unwrap_or(0)).filter_map(|n| source.image(n).map(|(path, _)| path)).collect();
    refuse_overwriting(&args.output, &images)?;
    let mut session = Session::open(&source, &args.output, args.every, args.fps)?;
    let resumed = session.progress();
    if args.detect {
        let filled = prefill(&source, &mut session, &args.python, args.person)?;
        session.save()?;
        eprintln!(
            "reconstruct annotate: the detector placed points in {filled} frames: drag those that are wrong, Enter keeps \
             the rest (orange rings: the detector was unsure)"
        );
    }
    let (session_fps, video) = (session.fps_source(), source.is_video());
    let prior = reconstruct::load_prior(args.model.as_deref())?;
    let listener = Listener::bind(args.port)
        .map_err(|e| Failure::other(format!("cannot listen on 127.0.0.1:{}: {e}", args.port)))?;
    let app = std::sync::Arc::new(App::new(
        source,
        session,
        Box::new(move |annotations| preview(annotations, &prior)),
        listener.port(),
    ));
    // Set before the address is printed, so that no Ctrl-C goes without the summary. Every change
    // is on disk already: the signal handler (which also removes an interrupted save's temporary
    // file) only prints it, then ends the process as the signal would.
    let (watched, output) = (app.clone(), args.output.clone());
    pointlight_fileio::before_signal_exit(move || eprintln!("{}", summary(watched.progress(), &output)));
    // What the session is, before the address: whoever reads the address may stop the server at
    // once, and these lines must have been said by then.
    if session_fps == FpsSource::Default {
        eprintln!(
            "reconstruct annotate: frames at {DEFAULT_ANNOTATION_FPS} fps, written into {} (the default: give --fps F for {})",
            args.output.display(),
            if video { "another sampling rate" } else { "the rate the images were taken at" }
        );
    }
    if resumed.complete + resumed.half_done > 0 {
        eprintln!("reconstruct annotate: resuming: {} complete, {} half done", resumed.complete, resumed.half_done);
    }
    let mut stdout = std::io::stdout();
    writeln!(stdout, "{}", listener.url()).and_then(|()| stdout.flush()).map_err(Failure::other)?;
    eprintln!(
        "reconstruct annotate: open {} in a browser; every change is saved to {} (Ctrl-C to stop)",
        listener.url(),
        args.output.display()
    );
    serve(listener, &app);
    eprintln!("{}", summary(app.progress(), &args.output));
    Ok(())
}

/// What was saved where, and the command that turns it into 3D.
fn summary(progress: Progress, output: &Path) -> String {
    let Progress { complete, half_done } = progress;
    let mut text = format!("reconstruct annotate: stopped; {complete} complete frame(s) saved to {}", output.display());
    if half_done > 0 {
        text += &format!(", {half_done} half done kept in {}", sidecar_path(output).display());
    }
    if complete > 0 {
        // Named after the clicks, so that successive clips do not overwrite each other's poses.
        let poses = crate::beside(output, ".pose2d.json", ".pose3d.json");
        text += &format!("\nnext: reconstruct {} -o {}", crate::shell_word(output), crate::shell_word(&poses));
    } else {
        text += "\nnext: run the same command again to go on annotating";
    }
    text
}

/// "Reconstruct now": what `reconstruct` makes of the same clicks with its defaults.
pub fn preview(annotations: &pose2d::Document, prior: &Prior) -> Result<pose3d::Document, String> {
    let request = Request { annotations, lengths: Lengths::Estimated { height: None }, options: Options::default() };
    let mut outcome = request.run(prior).map_err(|e| e.to_string())?;
    outcome.place(request.options.camera, true);
    Ok(outcome.to_pose3d())
}
