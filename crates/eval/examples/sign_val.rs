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
    let subjects: Vec<String> = std::env::args().skip(1).collect();
    let weights: Vec<f64> =
        std::env::var("WEIGHTS").map_or(vec![0.0, 2.0], |v| v.split(',').map(|x| x.parse().unwrap()).collect());
    let mut pooled = vec![[0.0f64; 4]; 2 * weights.len()];
    for subject in &subjects {
        let train_on: Vec<&str> = p.train_subjects().into_iter().filter(|s| s != subject).collect();
        let t0 = std::time::Instant::now();
        let prior = p.train_prior(&train_on).unwrap();
        let train_s = t0.elapsed().as_secs_f64();
        let clips = p.clips_of(subject).unwrap();
        let mut line = format!(
            "{subject} train {train_s:.1}s fit-acc {:.1}%",
            100.0 * prior.info().sign_fit.map_or(0.0, |f| f.accuracy)
        );
        for (k, kind) in [CameraKind::Orthographic, CameraKind::Pinhole].into_iter().enumerate() {
            let views = make_views(&clips, kind, 2.0, 2026);
            let (mut right, mut counted) = (0usize, 0usize);
            for v in &views {
                let z = prior.signs().unwrap().logits(&v.clicks, 30.0);
                for (t, truth) in v.truth.iter().enumerate() {
                    for seg in pointlight_skeleton::Segment::ALL {
                        let dz = truth.segment_vector(seg)[2];
                        if dz.abs() > 0.3 * truth.segment_length(seg) {
                            counted += 1;
                            right += usize::from((z[t][seg.index()] > 0.0) == (dz > 0.0));
                        }
                    }
                }
            }
            line += &format!(" | {kind:?} net {:.1}%", 100.0 * right as f64 / counted as f64);
            for (wi, &w) in weights.iter().enumerate() {
                let r: Vec<[f64; 4]> = views
                    .par_iter()
                    .map(|v| {
                        let lengths = LengthSource::True.lengths(v, &prior.bone_lengths().mean).unwrap();
                        let s = Settings { sign_weight: w, ..Settings::default() };
                        let pred =
                            predict(v, Method::Lift(Search::Sequence), &lengths, ScaleSource::Estimated, &prior, &s)
                                .unwrap();
                        let mut acc = [0.0; 4];
                        for (a, b) in pred.iter().zip(&v.truth) {
                            acc[0] += mpjpe_root(a, b);
                            acc[1] += 1.0;
                            let m = marks(a, b);
                            acc[2] += m.iter().filter(|m| **m == Mark::Right).count() as f64;
                            acc[3] += m.iter().filter(|m| **m != Mark::Uncounted).count() as f64;
                        }
                        acc
                    })
                    .collect();
                let s = r.iter().fold([0.0; 4], |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]);
                let slot = &mut pooled[2 * wi + k];
                for i in 0..4 {
                    slot[i] += s[i];
                }
                line += &format!(" w{w}: {:.1} mm {:.1}%", 1000.0 * s[0] / s[1], 100.0 * s[2] / s[3]);
            }
        }
        println!("{line}");
    }
    for (wi, w) in weights.iter().enumerate() {
        let o = pooled[2 * wi];
        let q = pooled[2 * wi + 1];
        println!(
            "pooled w{w}: ortho {:.1} mm {:.1}% pinhole {:.1} mm {:.1}% both {:.1} mm",
            1000.0 * o[0] / o[1],
            100.0 * o[2] / o[3],
            1000.0 * q[0] / q[1],
            100.0 * q[2] / q[3],
            1000.0 * (o[0] + q[0]) / (o[1] + q[1])
        );
    }
}
