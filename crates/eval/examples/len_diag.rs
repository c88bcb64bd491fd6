use pointlight_eval::harness::*;
use pointlight_eval::lengths::{reproportion, BODIES};
use pointlight_eval::protocol::*;
use pointlight_lift::{reconstruct_measuring_lengths, BoneLengths, Search};
use pointlight_mocap::{FrameRates, PathGlobs};
use rayon::prelude::*;
use std::path::Path;

fn main() {
    let rates = FrameRates::read(Path::new("models/frame-rates.txt")).unwrap();
    let mut p = Protocol::load(Path::new("../shared/data"), &rates, 2026, false).unwrap();
    p.lengths_from =
        PathGlobs::new(vec!["cmu-cc-bvh/**".into(), "cmu-asf-bvh/**".into(), "asf-amc/**".into()]).unwrap();
    let subject = std::env::args().nth(1).unwrap();
    let body = std::env::args().nth(2).map_or(0, |b| b.parse().unwrap());
    let cam = if std::env::args().nth(3).as_deref() == Some("pinhole") {
        CameraKind::Pinhole
    } else {
        CameraKind::Orthographic
    };
    let train_on: Vec<&str> = p.train_subjects().into_iter().filter(|s| *s != subject).collect();
    let prior = p.train_prior(&train_on).unwrap();
    let mean = BoneLengths::new(prior.bone_lengths().mean).unwrap();
    let mut clips = p.clips_of(&subject).unwrap();
    for c in clips.iter_mut() {
        for f in c.frames.iter_mut() {
            *f = reproportion(f, &BODIES[body].factors);
        }
    }
    let views = make_views(&clips, cam, 3.0, 2026);
    let settings = Settings::default();
    if std::env::var("PERGROUP").is_ok() {
        use pointlight_eval::harness::Score;
        let groups: [(&str, &[usize]); 8] = [
            ("none", &[]),
            ("shoulders", &[0]),
            ("upper arms", &[1, 3]),
            ("forearms", &[2, 4]),
            ("hips", &[5]),
            ("thighs", &[6, 8]),
            ("shins", &[7, 9]),
            ("torso", &[10]),
        ];
        let sc: Vec<Vec<Score>> = views
            .par_iter()
            .map(|v| {
                let truth = v.true_lengths();
                let opts = settings.options(v.camera, Search::Sequence);
                let (_, m) =
                    reconstruct_measuring_lengths(&v.annotations(), &prior, &mean, &opts, mean.implied_height(), 1)
                        .unwrap();
                let e = m.lengths.0;
                let k: f64 = e.iter().sum::<f64>() / truth.iter().sum::<f64>();
                groups
                    .iter()
                    .map(|(_, g)| {
                        let mut w = e;
                        for &i in g.iter() {
                            w[i] = truth[i] * k;
                        }
                        let pred = predict(
                            v,
                            Method::Lift(Search::Sequence),
                            &BoneLengths::new(w).unwrap(),
                            ScaleSource::Estimated,
                            &prior,
                            &settings,
                        )
                        .unwrap();
                        Score::of_clip(&pred, &v.truth)
                    })
                    .collect()
            })
            .collect();
        for (gi, (name, _)) in groups.iter().enumerate() {
            let mut s = Score::default();
            sc.iter().for_each(|x| s.merge(&x[gi]));
            println!("true {name}: PA {:.1} root {:.1}", s.mean_mpjpe_procrustes(), s.mean_mpjpe_root());
        }
        return;
    }
    if std::env::var("POTENTIAL").is_ok() {
        use pointlight_eval::harness::Score;
        let sc: Vec<[Score; 4]> = views
            .par_iter()
            .map(|v| {
                let truth = v.true_lengths();
                let opts = settings.options(v.camera, Search::Sequence);
                let rounds: usize = std::env::var("ROUNDS").map_or(1, |r| r.parse().unwrap());
                let (r, m) = reconstruct_measuring_lengths(
                    &v.annotations(),
                    &prior,
                    &mean,
                    &opts,
                    mean.implied_height(),
                    rounds,
                )
                .unwrap();
                let est: Vec<_> = r.frames.iter().map(|f| f.chosen.pose).collect();
                let e = m.lengths.0;
                let mut w = e;
                let k = (e[1] + e[2] + e[6] + e[7] + e[10]) / (truth[1] + truth[2] + truth[6] + truth[7] + truth[10]);
                w[0] = truth[0] * k;
                w[5] = truth[5] * k;
                let wl = BoneLengths::new(w).unwrap();
                let with_w =
                    predict(v, Method::Lift(Search::Sequence), &wl, ScaleSource::Estimated, &prior, &settings).unwrap();
                let same =
                    predict(v, Method::Lift(Search::Sequence), &m.lengths, ScaleSource::Estimated, &prior, &settings)
                        .unwrap();
                let tl = predict(
                    v,
                    Method::Lift(Search::Sequence),
                    &BoneLengths::new(truth).unwrap(),
                    ScaleSource::Estimated,
                    &prior,
                    &settings,
                )
                .unwrap();
                let ss = Score::of_clip(&est, &v.truth);
                let st = Score::of_clip(&tl, &v.truth);
                eprintln!(
                    "VIEW {} est {:.1} true {:.1} widths {:+.1}% {:+.1}%",
                    v.label,
                    ss.mean_mpjpe_procrustes(),
                    st.mean_mpjpe_procrustes(),
                    100.0 * (e[0] / e[1] / (truth[0] / truth[1]) - 1.0),
                    100.0 * (e[5] / e[1] / (truth[5] / truth[1]) - 1.0)
                );
                [
                    Score::of_clip(&est, &v.truth),
                    Score::of_clip(&same, &v.truth),
                    Score::of_clip(&with_w, &v.truth),
                    Score::of_clip(&tl, &v.truth),
                ]
            })
            .collect();
        for k in 0..4 {
            let mut s = Score::default();
            sc.iter().for_each(|x| s.merge(&x[k]));
            println!(
                "{}: PA {:.1} root {:.1}",
                ["estimated (reconstruct)", "estimated lengths via predict", "estimated + true widths", "true"][k],
                s.mean_mpjpe_procrustes(),
                s.mean_mpjpe_root()
            );
        }
        return;
    }
    let rows: Vec<[[f64; 11]; 2]> = views
        .par_iter()
        .map(|v| {
            let truth = v.true_lengths();
            let tsum: f64 = truth.iter().sum();
            let opts = settings.options(v.camera, Search::Sequence);
            let mut out = [[0.0; 11]; 2];
            for (k, rounds) in [0usize, 1].into_iter().enumerate() {
                let (_, m) = reconstruct_measuring_lengths(
                    &v.annotations(),
                    &prior,
                    &mean,
                    &opts,
                    mean.implied_height(),
                    rounds,
                )
                .unwrap();
                let e = m.lengths.0;
                let esum: f64 = e.iter().sum();
                for i in 0..11 {
                    out[k][i] = (e[i] / esum / (truth[i] / tsum)).ln() * 100.0;
                }
            }
            out
        })
        .collect();
    let names = [
        "shoulders",
        "l_uarm",
        "l_farm",
        "r_uarm",
        "r_farm",
        "hips",
        "l_thigh",
        "l_shin",
        "r_thigh",
        "r_shin",
        "torso",
    ];
    for k in 0..2 {
        println!("rounds {k}: segment  mean%  rms%");
        for i in 0..11 {
            let m: f64 = rows.iter().map(|r| r[k][i]).sum::<f64>() / rows.len() as f64;
            let rms: f64 = (rows.iter().map(|r| r[k][i].powi(2)).sum::<f64>() / rows.len() as f64).sqrt();
            println!("  {:10} {:+5.1} {:5.1}", names[i], m, rms);
        }
    }
}
