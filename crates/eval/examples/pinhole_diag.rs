use pointlight_eval::harness::*;
use pointlight_eval::metrics::{marks, mpjpe_root, Mark};
use pointlight_eval::protocol::*;
use pointlight_lift::Search;
use pointlight_mocap::{FrameRates, PathGlobs};
use rayon::prelude::*;
use std::path::Path;

fn main() {
    let rates = FrameRates::read(Path::new("models/frame-rates.txt")).unwrap();
    let mut p = Protocol::load(Path::new("../shared/data"), &rates, 2026, false).unwrap();
    p.lengths_from =
        PathGlobs::new(vec!["cmu-cc-bvh/**".into(), "cmu-asf-bvh/**".into(), "asf-amc/**".into()]).unwrap();
    let subject = std::env::args().nth(1).unwrap_or("002".into());
    let cam = if std::env::args().nth(2).as_deref() == Some("ortho") {
        CameraKind::Orthographic
    } else {
        CameraKind::Pinhole
    };
    let scale =
        if std::env::args().nth(3).as_deref() == Some("true") { ScaleSource::True } else { ScaleSource::Estimated };
    let train_on: Vec<&str> = p.train_subjects().into_iter().filter(|s| *s != subject).collect();
    let prior = p.train_prior(&train_on).unwrap();
    let clips = p.clips_of(&subject).unwrap();
    let views = make_views(&clips, cam, 2.0, 2026);
    for kind in [CameraKind::Orthographic, CameraKind::Pinhole] {
        let (mut right, mut counted, mut conf_wrong) = (0usize, 0usize, 0usize);
        for v in make_views(&clips, kind, 2.0, 2026) {
            let z = prior.signs().unwrap().logits(&v.clicks, 30.0);
            for (t, truth) in v.truth.iter().enumerate() {
                for seg in pointlight_skeleton::Segment::ALL {
                    let dz = truth.segment_vector(seg)[2];
                    if dz.abs() > 0.3 * truth.segment_length(seg) {
                        counted += 1;
                        let zz = z[t][seg.index()];
                        if (zz > 0.0) == (dz > 0.0) {
                            right += 1
                        } else if zz.abs() > 2.0 {
                            conf_wrong += 1
                        }
                    }
                }
            }
        }
        println!(
            "{kind:?}: network alone {:.1}% right, confidently (|z|>2) wrong {:.1}%",
            100.0 * right as f64 / counted as f64,
            100.0 * conf_wrong as f64 / counted as f64
        );
    }
    for (i, clip) in clips.iter().enumerate() {
        if clip.label != "002_10@0" {
            continue;
        }
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
        rng.set_stream(2 * i as u64 + 1);
        let cam = pointlight_eval::camera::Camera::random_pinhole(&mut rng, &clip.frames);
        let pointlight_eval::camera::Projection::Pinhole { position, .. } = cam.projection else { panic!() };
        let d = -cam.to_camera(clip.frames[0].mid_hip())[2];
        println!("rotation {:?} position {:?} depth {d:.2}", cam.rotation, position);
        let ortho = pointlight_eval::camera::Camera {
            rotation: cam.rotation,
            projection: pointlight_eval::camera::Projection::Orthographic {
                scale: 1000.0 / d,
                centre: clip.frames[0].mid_hip(),
            },
        };
        let pin: Vec<_> = clip.frames.iter().map(|p| cam.project(p)).collect();
        let orth: Vec<_> = clip.frames.iter().map(|p| ortho.project(p)).collect();
        let zp = prior.signs().unwrap().logits(&pin, 30.0);
        let zo = prior.signs().unwrap().logits(&orth, 30.0);
        for t in (90..120).step_by(3) {
            println!(
                "t {t} pin {:+.1} ortho {:+.1} true {:+.2}",
                zp[t][8],
                zo[t][8],
                cam.truth(&clip.frames[t]).segment_vector(pointlight_skeleton::Segment::ALL[8])[2]
            );
        }
    }
    let rows: Vec<(String, f64, f64, usize, usize, usize)> = views
        .par_iter()
        .map(|v| {
            let lengths = LengthSource::True.lengths(v, &prior.bone_lengths().mean).unwrap();
            let run = |w: f64| {
                let s = Settings { sign_weight: w, ..Settings::default() };
                let pred = predict(v, Method::Lift(Search::Sequence), &lengths, scale, &prior, &s).unwrap();
                let e: f64 = pred.iter().zip(&v.truth).map(|(a, b)| mpjpe_root(a, b)).sum::<f64>() / pred.len() as f64;
                let wrong: usize = pred
                    .iter()
                    .zip(&v.truth)
                    .map(|(a, b)| marks(a, b).iter().filter(|m| **m == Mark::Wrong).count())
                    .sum();
                let counted: usize = pred
                    .iter()
                    .zip(&v.truth)
                    .map(|(a, b)| marks(a, b).iter().filter(|m| **m != Mark::Uncounted).count())
                    .sum();
                (e, wrong, counted)
            };
            let (e0, w0, c) = run(0.0);
            let (e2, w2, _) = run(2.0);
            if v.label == "002_10@0" || v.label == "002_09@240" {
                let seg = if v.label == "002_10@0" { 8 } else { 6 };
                let z = prior.signs().unwrap().logits(&v.clicks, 30.0);
                let s0 = Settings { sign_weight: 0.0, ..Settings::default() };
                let s2 = Settings { sign_weight: 2.0, ..Settings::default() };
                let p0 = predict(v, Method::Lift(Search::Sequence), &lengths, scale, &prior, &s0).unwrap();
                let p2 = predict(v, Method::Lift(Search::Sequence), &lengths, scale, &prior, &s2).unwrap();
                let sg = pointlight_skeleton::Segment::ALL[seg];
                let mut line = String::new();
                for t in (0..v.truth.len()).step_by(3) {
                    let tz = v.truth[t].segment_vector(sg)[2] / v.truth[t].segment_length(sg);
                    line += &format!(
                        "{t}: true {:+.2} logit {:+.1} w0 {:+.2} w2 {:+.2}\n",
                        tz,
                        z[t][seg],
                        p0[t].segment_vector(sg)[2] / v.truth[t].segment_length(sg),
                        p2[t].segment_vector(sg)[2] / v.truth[t].segment_length(sg)
                    );
                }
                println!("{} {:?}\n{}", v.label, sg, line);
            }
            if v.label == "002_09@240" || v.label == "002_10@0" {
                for w in [0.0, 2.0] {
                    let s = Settings { sign_weight: w, ..Settings::default() };
                    let pred = predict(v, Method::Lift(Search::Sequence), &lengths, scale, &prior, &s).unwrap();
                    let mut dz = [0.0f64; 11];
                    for (a, b) in pred.iter().zip(&v.truth) {
                        for seg in pointlight_skeleton::Segment::ALL {
                            dz[seg.index()] += (a.segment_vector(seg)[2] - b.segment_vector(seg)[2]).abs() * 1000.0
                                / pred.len() as f64;
                        }
                    }
                    println!("{} w{} dz err per segment mm: {:?}", v.label, w, dz.map(|x| (x * 10.0).round() / 10.0));
                }
            }
            (v.label.clone(), e0, e2, w0, w2, c)
        })
        .collect();
    let mut rows = rows;
    rows.sort_by(|a, b| (b.2 - b.1).total_cmp(&(a.2 - a.1)));
    let n = rows.len() as f64;
    println!(
        "mean w0 {:.1} w2 {:.1}",
        rows.iter().map(|r| r.1).sum::<f64>() / n * 1000.0,
        rows.iter().map(|r| r.2).sum::<f64>() / n * 1000.0
    );
    for r in rows.iter().take(15).chain(rows.iter().rev().take(8)) {
        println!(
            "{:<24} w0 {:6.1} w2 {:6.1} d {:+6.1}  wrong {:4} -> {:4} / {}",
            r.0,
            r.1 * 1000.0,
            r.2 * 1000.0,
            (r.2 - r.1) * 1000.0,
            r.3,
            r.4,
            r.5
        );
    }
}
