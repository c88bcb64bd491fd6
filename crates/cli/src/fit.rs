//! `train-prior fit` (mocap → model file + model card) and `train-prior check-model`
//! (the committed model loads, is consistent with the current code and, where the data is
//! present, is reproduced bit for bit by retraining).

use crate::{check_output, output_failure, refuse_stdout, shown, Failure};
use indicatif::ProgressBar;
use pointlight_fileio::input::{read_text, Content};
use pointlight_fileio::{remove_output, write_atomic};
use pointlight_mocap::{extract_tree, ExtractOptions, FrameRateRule, FrameRates, MocapError, PathGlobs};
use pointlight_prior::data::{data_digest, subject_of};
use pointlight_prior::{
    checksum_hex, evaluate, train, DataOrigin, HeldOut, Prior, SignTraining, SourceSummary, Take, TrainEvent,
    TrainParams, Trained, Weighting,
};
use pointlight_skeleton::ranges::FPS;
use pointlight_skeleton::Sequence;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Mocap folders (searched recursively for .bvh and .amc, zips inside included), zip archives, or single motion files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The model file to write; the model card goes beside it with the extension `.json`.
    #[arg(long, short)]
    pub output: PathBuf,
    /// Components of the upper- and of the lower-body GMM.
    #[arg(long, default_value_t = TrainParams::default().components)]
    pub components: usize,
    /// Components of the coupling GMM.
    #[arg(long, default_value_t = TrainParams::default().coupling_components)]
    pub coupling_components: usize,
    #[arg(long, default_value_t = TrainParams::default().seed)]
    pub seed: u64,
    /// EM stops when the relative gain of the mean log-likelihood is below this.
    #[arg(long, default_value_t = TrainParams::default().tolerance)]
    pub tol: f64,
    #[arg(long, default_value_t = TrainParams::default().max_iter)]
    pub max_iter: usize,
    /// EM restarts per GMM (the best is kept).
    #[arg(long, default_value_t = TrainParams::default().n_init)]
    pub n_init: usize,
    /// Poses taken per second of motion (0.1 to 10,000).
    #[arg(long, default_value_t = TrainParams::default().sample_hz, value_parser = |s: &str| FPS.parse(s))]
    pub sample_hz: f64,
    /// Count a take longer than this many seconds as this long (sampled more sparsely over its
    /// whole length) [default: no cap].
    #[arg(long, value_name = "SECONDS", value_parser = crate::positive)]
    pub take_seconds: Option<f64>,
    /// Likewise for all the takes of one subject (a CMU subject number, else the file's folder)
    /// [default without either cap: 60].
    #[arg(long, value_name = "SECONDS", value_parser = crate::positive)]
    pub subject_seconds: Option<f64>,
    /// Count every second of motion the same: no caps.
    #[arg(long, conflicts_with_all = ["take_seconds", "subject_seconds"])]
    pub uncapped: bool,
    /// Added to every covariance diagonal.
    #[arg(long, default_value_t = TrainParams::default().reg_covar)]
    pub reg_covar: f64,
    /// Epochs of the depth-sign network (0: the model has none, and `reconstruct` uses the GMMs
    /// alone; at most 100,000).
    #[arg(long, default_value_t = SignTraining::default().epochs as u64, value_parser = clap::value_parser!(u64).range(0..=pointlight_prior::MAX_SIGN_EPOCHS as u64))]
    pub sign_epochs: u64,
    /// Width of the depth-sign network's hidden layers (1 to 4096).
    #[arg(long, default_value_t = SignTraining::default().hidden as u64, value_parser = clap::value_parser!(u64).range(1..=4096))]
    pub sign_hidden: u64,
    /// Do not add the left-right mirror image of each pose.
    #[arg(long)]
    pub no_mirror: bool,
    /// Leave this subject's files out of training (e.g. 002); they are scored as held-out data.
    #[arg(long = "exclude-subject", value_name = "SUBJECT")]
    pub exclude_subjects: Vec<String>,
    /// A held-out table (written with --record-heldout) to copy into the model card.
    #[arg(long, value_name = "TABLE.json")]
    pub evidence: Option<PathBuf>,
    /// Add this run's held-out result as a row of TABLE.json (created if absent).
    #[arg(long, value_name = "TABLE.json", requires = "exclude_subjects")]
    pub record_heldout: Option<PathBuf>,
    /// Train without the files that cannot be read (listed in the summary) instead of stopping.
    #[arg(long)]
    pub skip_bad: bool,
    /// Frame-rate rules for the dump: lines of `<glob> <fps>` matched on paths relative to each input.
    #[arg(long, value_name = "FILE")]
    pub frame_rates: Option<PathBuf>,
    /// Only files matching this glob (on paths relative to each input; repeatable) make the
    /// bone-length statistics, the body `reconstruct` assumes when told no lengths; every file
    /// still trains the pose prior [default: every file].
    #[arg(long, value_name = "GLOB")]
    pub lengths_from: Vec<String>,
    /// No progress display and no summary.
    #[arg(long, short)]
    pub quiet: bool,
}

impl Args {
    fn params(&self) -> TrainParams {
        TrainParams {
            components: self.components,
            coupling_components: self.coupling_components,
            seed: self.seed,
            tolerance: self.tol,
            max_iter: self.max_iter,
            n_init: self.n_init,
            mirror: !self.no_mirror,
            sample_hz: self.sample_hz,
            weighting: Weighting::from_flags(self.take_seconds, self.subject_seconds, self.uncapped),
            reg_covar: self.reg_covar,
            signs: SignTraining {
                epochs: self.sign_epochs as usize,
                hidden: self.sign_hidden as usize,
                ..SignTraining::default()
            },
            ..TrainParams::default()
        }
    }
}

/// The mocap split into training and held-out sequences by subject.
/// A training sequence's subject, its folder relative to the input it was found in, and whether
/// it counts towards the bone-length statistics.
struct Origin {
    subject: String,
    folder: String,
    lengths: bool,
}

struct Data {
    train: Vec<Sequence>,
    /// Where each training sequence came from.
    train_origins: Vec<Origin>,
    /// `(relative path, SHA-256)` of every file the training sequences came from (ASF skeletons included).
    train_files: Vec<(String, [u8; 32])>,
    held_out: Vec<Sequence>,
    /// The files that could not be read (kept only with `--skip-bad`: otherwise they stop the fit).
    skipped: Vec<MocapError>,
    /// How many files the frame-rate rules gave another frame rate.
    fps_overridden: usize,
    /// Folders met again through links, walked once.
    walked_once: Vec<PathBuf>,
}

/// How to read the data: the frame-rate rules, whether unreadable files are skipped, and which
/// files make the bone-length statistics.
struct Reading {
    frame_rates: FrameRates,
    skip_bad: bool,
    lengths_from: PathGlobs,
}

fn load_data(inputs: &[PathBuf], exclude: &[String], reading: &Reading, bar: &ProgressBar) -> Result<Data, Failure> {
    let mut data = Data {
        train: Vec::new(),
        train_origins: Vec::new(),
        train_files: Vec::new(),
        held_out: Vec::new(),
        skipped: Vec::new(),
        fps_overridden: 0,
        walked_once: Vec::new(),
    };
    let options = ExtractOptions::default();
    let on_file = |relative: &str| {
        bar.inc(1);
        bar.set_message(format!("read {}", crate::for_terminal(relative)));
    };
    let mut files = 0;
    for input in inputs {
        let report = extract_tree(input, &options, &reading.frame_rates, &on_file);
        files += report.extracted.len() + report.skipped.len();
        data.skipped.extend(report.skipped);
        data.walked_once.extend(report.walked_once);
        for file in report.extracted {
            data.fps_overridden += usize::from(file.fps_overridden);
            let subject = subject_of(file.named()).unwrap_or_default();
            if exclude.contains(&subject) {
                data.held_out.push(file.sequence);
                continue;
            }
            let folder = file.relative.rsplit_once('/').map_or("", |(folder, _)| folder).to_string();
            data.train_origins.push(Origin { subject, folder, lengths: reading.lengths_from.contains(&file.relative) });
            data.train_files.extend(file.inputs);
            data.train.push(file.sequence);
        }
    }
    if !reading.skip_bad && !data.skipped.is_empty() {
        return Err(Failure::input(format!(
            "{} of {files} motion files could not be read (give --skip-bad to train without them):\n  {}",
            data.skipped.len(),
            data.skipped.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n  ")
        )));
    }
    if data.train.is_empty() {
        return Err(Failure::input(format!(
            "no usable motion file in {} (after excluding subjects {:?}; {} skipped)",
            inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
            exclude,
            data.skipped.len()
        )));
    }
    Ok(data)
}

/// The training spinner: files read, then what is being fitted.
const FIT_SPINNER: &str = "{spinner} [{elapsed}] {pos} files | {msg}";

/// Reads the data, trains, and attaches the data summary and the held-out evaluation.
fn train_on(
    inputs: &[PathBuf],
    exclude: &[String],
    params: &TrainParams,
    reading: &Reading,
    bar: &ProgressBar,
) -> Result<(Trained, Data), Failure> {
    let data = load_data(inputs, exclude, reading, bar)?;
    bar.set_message(format!("{} sequences read, fitting", data.train.len()));
    let mut on_event = |event: TrainEvent| match event {
        TrainEvent::Started { term, poses, components } => {
            bar.set_message(format!("{} GMM: {poses} poses, {components} components", term.name()))
        }
        TrainEvent::Iteration { term, restart, iteration, mean_log_likelihood } => bar.set_message(format!(
            "{} GMM restart {restart} iteration {iteration}: mean log-likelihood {mean_log_likelihood:.5}",
            term.name()
        )),
        TrainEvent::Signs { poses, epochs } => {
            bar.set_message(format!("depth-sign network: {poses} poses, {epochs} epochs"))
        }
    };
    let takes: Vec<Take<'_>> = data
        .train
        .iter()
        .zip(&data.train_origins)
        .map(|(sequence, origin)| Take { subject: &origin.subject, sequence, lengths: origin.lengths })
        .collect();
    let trained = train(&takes, params, &mut on_event).map_err(Failure::input)?;
    let digest = data_digest(&data.train_files);
    let sources = source_summaries(&data, &trained.report);
    let mut prior = trained.prior.with_data(DataOrigin {
        digest,
        files: data.train_files.len() as u64,
        excluded_subjects: exclude.to_vec(),
        sources,
        frame_rates: reading.frame_rates.rules().iter().map(|r| (r.pattern.clone(), r.fps)).collect(),
        lengths_from: reading.lengths_from.patterns().to_vec(),
    });
    if let Some((log_likelihood, poses)) = evaluate(&prior, &data.held_out) {
        prior = prior.with_held_out(HeldOut { subjects: exclude.to_vec(), poses: poses as u64, log_likelihood });
    }
    Ok((Trained { prior, report: trained.report }, data))
}

/// Files, subjects, bodies, seconds of motion and poses kept of each source folder, sorted by folder.
fn source_summaries(data: &Data, report: &pointlight_prior::TrainReport) -> Vec<SourceSummary> {
    type Seen<'a> = (SourceSummary, BTreeSet<&'a str>, BTreeSet<usize>);
    let mut sources: BTreeMap<&str, Seen<'_>> = BTreeMap::new();
    let takes = data.train.iter().zip(&data.train_origins).zip(&report.poses_per_take).zip(&report.body_of_take);
    for (((sequence, Origin { folder, subject, .. }), &poses), body) in takes {
        let (source, subjects, bodies) = sources.entry(folder.as_str()).or_insert_with(|| {
            let empty =
                SourceSummary { folder: folder.clone(), files: 0, subjects: 0, bodies: 0, seconds: 0.0, poses: 0 };
            (empty, BTreeSet::new(), BTreeSet::new())
        });
        source.files += 1;
        source.seconds += sequence.frames.len() as f64 / sequence.fps;
        source.poses += poses as u64;
        subjects.insert(subject.as_str());
        bodies.extend(*body);
    }
    sources
        .into_values()
        .map(|(source, subjects, bodies)| SourceSummary {
            subjects: subjects.len() as u64,
            bodies: bodies.len() as u64,
            ..source
        })
        .collect()
}

/// `models/prior-v1.bin` → `models/prior-v1.json`.
pub fn card_path(model: &Path) -> PathBuf {
    model.with_extension("json")
}

fn read_json(path: &Path) -> Result<serde_json::Value, Failure> {
    let text = read_text(path, Content::Json).map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| Failure::input(format!("{}: {}", path.display(), pointlight_skeleton::json::placed(&e))))
}

fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), Failure> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        w.write_all(b"\n")
    })
    .map_err(|e| output_failure(path, e))
}

/// Replaces (or adds) this configuration's row in the held-out table, rows sorted by configuration.
fn record_heldout(table_path: &Path, prior: &Prior, seconds: f64) -> Result<(), Failure> {
    let info = prior.info();
    let held_out = info.held_out.as_ref().ok_or_else(|| {
        Failure::input(format!(
            "--record-heldout: the excluded subjects {:?} have no usable frames",
            info.data.origin.excluded_subjects
        ))
    })?;
    let mut table = if table_path.exists() {
        read_json(table_path)?
    } else {
        serde_json::json!({
            "what": "mean log-likelihood per pose of held-out subjects (train-prior fit --exclude-subject ... --record-heldout)",
            "rows": [],
        })
    };
    let t = &info.training;
    let row = serde_json::json!({
        "components": t.components,
        "coupling_components": t.coupling_components,
        "mirror": t.mirror,
        "sample_hz": t.sample_hz,
        "weighting": t.weighting,
        "reg_covar": t.reg_covar,
        "seed": t.seed,
        "held_out_subjects": held_out.subjects,
        "held_out_poses": held_out.poses,
        "train_poses": info.data.poses,
        "train": info.train_log_likelihood,
        "held_out": held_out.log_likelihood,
        "seconds": (seconds * 10.0).round() / 10.0,
    });
    // Rows are keyed and sorted by the parameters a sweep varies (reg_covar by its bits: f64 is not Ord).
    let key = |r: &serde_json::Value| {
        let reg = r["reg_covar"].as_f64().map(f64::to_bits);
        let weighting = r["weighting"].to_string();
        (reg, weighting, r["mirror"].as_bool(), r["components"].as_u64(), r["coupling_components"].as_u64())
    };
    let rows = table["rows"]
        .as_array_mut()
        .ok_or_else(|| Failure::input(format!("{}: no \"rows\" array", table_path.display())))?;
    rows.retain(|r| key(r) != key(&row));
    rows.push(row);
    rows.sort_by_key(|r| key(r));
    write_json(table_path, &table)
}

/// How the caps read in the summary line ("" when there are none).
fn weighting_note(w: &Weighting) -> String {
    let cap = |what: &str, c: Option<f64>| c.map(|c| format!(", {what} capped at {c} s"));
    [cap("takes", w.take_seconds), cap("subjects", w.subject_seconds)].into_iter().flatten().collect()
}

/// Refuses a model path whose card would be the model itself, one that is not a plain file
/// (`/dev/null` would put the card at `/dev/null.json`), and either output over an input.
fn check_outputs(args: &Args) -> Result<(), Failure> {
    refuse_stdout("--output", &args.output, "the model card is written beside the model file")?;
    let card = card_path(&args.output);
    if card == args.output {
        return Err(Failure::input(format!(
            "{}: the model card is written beside the model with the extension .json, which would be the model \
             itself: give the model another extension (e.g. .bin)",
            shown(&args.output)
        )));
    }
    if std::fs::metadata(&args.output).is_ok_and(|m| !m.is_file()) {
        return Err(Failure::input(format!(
            "{}: is not a plain file; the model and its card {} need one (give a file path)",
            shown(&args.output),
            card.display()
        )));
    }
    let mut inputs: Vec<&Path> = args.inputs.iter().map(PathBuf::as_path).collect();
    inputs.extend([args.evidence.as_deref(), args.frame_rates.as_deref()].into_iter().flatten());
    check_output(&args.output, &inputs)?;
    check_output(&card, &inputs)
}

pub fn run(args: Args) -> Result<(), Failure> {
    check_outputs(&args)?;
    let start = Instant::now();
    let params = args.params();
    // Read the evidence first: a bad table must fail before minutes of training.
    let evidence = args.evidence.as_deref().map(read_json).transpose()?;
    let frame_rates = args.frame_rates.as_deref().map(FrameRates::read).transpose()?;
    let lengths_from =
        PathGlobs::new(args.lengths_from.clone()).map_err(|e| Failure::input(format!("--lengths-from: {e}")))?;
    let reading = Reading { frame_rates: frame_rates.unwrap_or_default(), skip_bad: args.skip_bad, lengths_from };
    let bar = crate::spinner(args.quiet, FIT_SPINNER);
    let (trained, data) = train_on(&args.inputs, &args.exclude_subjects, &params, &reading, &bar)?;
    bar.finish_and_clear();
    let prior = &trained.prior;
    let card = card_path(&args.output);
    // A run that fails leaves neither output: the card first, then the model, and the card
    // removed again if the model cannot be written.
    write_json(&card, &prior.model_card(evidence))?;
    if let Err(e) = prior.save(&args.output) {
        let _ = remove_output(&card);
        return Err(output_failure(&args.output, e));
    }
    let seconds = start.elapsed().as_secs_f64();
    if let Some(table) = &args.record_heldout {
        record_heldout(table, prior, seconds)?;
    }
    if !args.quiet {
        let r = &trained.report;
        let ll = prior.info().train_log_likelihood;
        eprintln!(
            "{} sequences ({} files skipped), {} poses kept ({} per second{}, {} degenerate dropped), {} fed to EM{}",
            data.train.len(),
            data.skipped.len(),
            r.source_poses,
            params.sample_hz,
            weighting_note(&params.weighting),
            r.dropped_poses,
            r.poses,
            if params.mirror { " with mirror images" } else { "" }
        );
        for error in &data.skipped {
            eprintln!("  skipped {}", crate::for_terminal(&error.to_string()));
        }
        if let Some(note) = crate::walked_once_note(&data.walked_once) {
            eprintln!("{}", crate::for_terminal(&note));
        }
        if data.fps_overridden > 0 {
            eprintln!(
                "{} files had their frame rate overridden (by {} --frame-rates rules)",
                data.fps_overridden,
                reading.frame_rates.rules().len()
            );
        }
        for source in &prior.info().data.origin.sources {
            eprintln!(
                "  {:<24} {:>3} files {:>3} subjects {:>3} bodies {:>7.1} s {:>6} poses",
                crate::for_terminal(&source.folder),
                source.files,
                source.subjects,
                source.bodies,
                source.seconds,
                source.poses
            );
        }
        for (name, fit) in [("upper", r.upper), ("lower", r.lower), ("coupling", r.coupling)] {
            eprintln!(
                "{name:>8}: mean log-likelihood {:.4}, {} iterations{}",
                fit.mean_log_likelihood,
                fit.iterations,
                if fit.converged { "" } else { " (not converged)" }
            );
        }
        eprintln!("   total: {:.4}", ll.total);
        if let Some(h) = &prior.info().held_out {
            eprintln!(
                "held out {:?}: {} poses, mean log-likelihood {:.4}",
                h.subjects, h.poses, h.log_likelihood.total
            );
        }
        eprintln!("wrote {} and {} in {seconds:.1} s", args.output.display(), card.display());
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// The model file (its card is expected beside it, extension `.json`).
    pub model: PathBuf,
    /// Mocap folder the model was trained on; when it exists, the data digest is compared and
    /// the model is retrained with its recorded parameters and compared bit for bit.
    #[arg(long)]
    pub mocap: Option<PathBuf>,
}

pub fn run_check(args: CheckArgs) -> Result<(), Failure> {
    let bytes = Prior::read_file(&args.model).map_err(Failure::input)?;
    let origin = args.model.display().to_string();
    let prior = Prior::verify_bytes(&bytes, &origin).map_err(Failure::input)?;
    println!("{origin}: loads, checksum holds, feature fingerprint and byte layout match this build");
    let card_file = card_path(&args.model);
    let card = read_json(&card_file)?;
    let checksum = checksum_hex(&bytes);
    if card["checksum_sha256"].as_str() != Some(checksum.as_str()) {
        return Err(Failure::input(format!(
            "{}: checksum_sha256 does not match {origin} ({checksum})",
            card_file.display()
        )));
    }
    println!("{}: matches the model file", card_file.display());
    let Some(mocap) = args.mocap.filter(|m| m.exists()) else {
        println!("no mocap folder given or present: digest and retraining checks skipped");
        return Ok(());
    };
    let info = prior.info();
    let bar = crate::spinner(true, FIT_SPINNER);
    let start = Instant::now();
    // As the model's fit: every file must read, at the frame rates it recorded.
    let rules =
        info.data.origin.frame_rates.iter().map(|(pattern, fps)| FrameRateRule { pattern: pattern.clone(), fps: *fps });
    let frame_rates = FrameRates::new(rules.collect()).map_err(|e| Failure::input(format!("{origin}: {e}")))?;
    let lengths_from =
        PathGlobs::new(info.data.origin.lengths_from.clone()).map_err(|e| Failure::input(format!("{origin}: {e}")))?;
    let reading = Reading { frame_rates, skip_bad: false, lengths_from };
    let (retrained, _) =
        train_on(std::slice::from_ref(&mocap), &info.data.origin.excluded_subjects, &info.training, &reading, &bar)?;
    if retrained.prior.info().data.origin.digest != info.data.origin.digest {
        return Err(Failure::input(format!(
            "{origin}: the training data in {} differs from the model's (digest {} vs {})",
            mocap.display(),
            retrained.prior.info().data.origin.digest,
            info.data.origin.digest
        )));
    }
    if retrained.prior.info().data.poses_digest != info.data.poses_digest {
        return Err(Failure::input(format!(
            "{origin}: the same files now give other poses (the mocap reader changed): retrain the model (make train-prior)"
        )));
    }
    prior
        .same_parameters(&retrained.prior)
        .map_err(|why| {
            Failure::input(format!(
                "{origin}: retraining on {} does not reproduce the model: {why} (the EM or the features changed: retrain with make train-prior, and bump FEATURE_VERSION if the features did)",
                mocap.display()
            ))
        })?;
    println!(
        "{}: data digest matches; retraining reproduces the model bit for bit ({:.1} s)",
        mocap.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
