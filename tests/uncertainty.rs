//! `calibrate --uncertainty` (issue 28): a seeded posterior of Table 1, its bands from
//! real runs, and its file byte for byte.

mod common;
use common::{scratch, tracksim};
use std::path::Path;

/// A small posterior into `dir` (its exit code and posterior.json): `steps` per walker,
/// `extra` flags added.
fn small(dir: &Path, seed: &str, steps: &str, extra: &[&str]) -> (Option<i32>, String) {
    let out = dir.join("dynamics.toml");
    let mut args = vec![
        "calibrate",
        "--uncertainty",
        "--design",
        "60",
        "--held-out",
        "16",
        "--walkers",
        "24",
        "--steps",
        steps,
        "--seed",
        seed,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = tracksim(&args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{:?}: {stderr}",
        o.status
    );
    let json = std::fs::read_to_string(dir.join("posterior.json")).unwrap();
    assert!(dir.join("calibration.md").is_file());
    (o.status.code(), json)
}

#[test]
fn a_small_seeded_posterior_has_every_table_1_entry_inside_its_band() {
    let dir = scratch("uncertainty", "table1");
    let (_, json) = small(&dir, "7", "600", &["--samples", "16"]);
    let p: serde_json::Value = serde_json::from_str(&json).unwrap();
    let bands = p["bands"].as_array().unwrap();
    // Eight Vref at each of To = 0.1 and 0.05 s; Table 1 is at 0.1.
    assert_eq!(bands.len(), 16);
    for b in bands.iter().filter(|b| b["to"] == 0.1) {
        let [lo, mid, hi] = [0, 1, 2].map(|k| b["band_mm"][k].as_f64().unwrap());
        let paper = b["paper_mm"].as_f64().unwrap();
        assert!(lo <= mid && mid <= hi, "{b}");
        assert!(
            lo <= paper && paper <= hi,
            "Table 1 {paper} mm outside {lo}–{hi}: {b}"
        );
        assert_eq!(b["inside"], true);
    }
    // To = 0.05 s is predicted, not compared: no paper figure, no verdict.
    for b in bands.iter().filter(|b| b["to"] == 0.05) {
        assert!(b["paper_mm"].is_null() && b["inside"].is_null(), "{b}");
    }
    // Every parameter and σ has its diagnostics; every kept sample is inside the priors.
    let marginals = p["chain"]["marginals"].as_array().unwrap();
    assert_eq!(marginals.len(), 9);
    for m in marginals {
        assert!(m["r_hat"].as_f64().unwrap() >= 0.9, "{m}");
    }
    let priors = p["parameters"].as_array().unwrap();
    for s in p["chain"]["samples"].as_array().unwrap() {
        for (v, prior) in s.as_array().unwrap().iter().zip(priors) {
            let (v, lo, hi) = (
                v.as_f64().unwrap(),
                prior["bounds"][0].as_f64().unwrap(),
                prior["bounds"][1].as_f64().unwrap(),
            );
            assert!(lo <= v && v <= hi, "{v} outside {prior}");
        }
        let sigma = s[8].as_f64().unwrap();
        assert!((0.01..=0.3).contains(&sigma), "σ {sigma}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn same_seed_same_posterior_byte_for_byte() {
    let (a, b, c) = (
        scratch("uncertainty", "seed-a"),
        scratch("uncertainty", "seed-b"),
        scratch("uncertainty", "seed-c"),
    );
    let (_, first) = small(&a, "3", "200", &["--samples", "8"]);
    let (_, again) = small(&b, "3", "200", &["--samples", "8"]);
    assert!(first == again, "same seed, different posterior.json");
    let (_, other) = small(&c, "4", "200", &["--samples", "8"]);
    assert_ne!(first, other, "the seed changes nothing");
    for d in [a, b, c] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_fixed_table_sigma_is_every_samples_sigma() {
    let dir = scratch("uncertainty", "fixed");
    let (_, json) = small(
        &dir,
        "1",
        "200",
        &["--table-sigma", "0.08", "--samples", "8"],
    );
    let p: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(p["table_sigma"], 0.08);
    for s in p["chain"]["samples"].as_array().unwrap() {
        assert_eq!(s[8], 0.08);
    }
    // Not a spread: bad input, nothing run.
    for bad in ["0", "-0.1", "2", "x"] {
        let o = tracksim(&["calibrate", "--uncertainty", "--table-sigma", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
    }
    // A `--set` the world refuses is the user's error, found before any run.
    let out = dir.join("bad").join("dynamics.toml");
    let o = tracksim(&[
        "calibrate",
        "--uncertainty",
        "--set",
        "dynamics.nonsense=1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.with_file_name("posterior.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Table 1's sweep (the circle, physics plant, the paper's controller, To = 0.1 s) at
/// samples of `posterior` into `out`, `extra` flags added.
fn circle_sweep(posterior: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "sweep",
        "circle",
        "--plant",
        "physics",
        "--tracker",
        "scaglia2010",
        "--to",
        "0.1",
        "--posterior",
        posterior.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    tracksim(&args)
}

#[test]
fn a_sweep_at_posterior_samples_has_every_table_1_entry_inside_its_band() {
    let dir = scratch("uncertainty", "sweep");
    small(&dir, "2", "300", &["--samples", "8"]);
    let posterior = dir.join("posterior.json");
    let out = dir.join("sweep");
    let o = circle_sweep(&posterior, &out, &["--samples", "12", "--json"]);
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 8);
    for r in rows {
        // Each cell ran once at each of the 12 samples.
        assert_eq!(r["seeds"], 12, "{r}");
        let [lo, mid, hi] = [0, 1, 2].map(|k| 1e3 * r["max_error_band_m"][k].as_f64().unwrap());
        let paper = r["paper_mm"].as_f64().unwrap();
        assert!(lo <= mid && mid <= hi, "{r}");
        assert!(
            lo <= paper && paper <= hi,
            "Table 1 {paper} mm outside {lo}–{hi}"
        );
        assert!(r["max_error_band_se_m"][2].as_f64().unwrap() >= 0.0);
    }
    let csv = std::fs::read_to_string(out.join("table.csv")).unwrap();
    assert!(csv.lines().next().unwrap().ends_with(
        "band_p05_mm,band_p50_mm,band_p95_mm,band_p05_se_mm,band_p50_se_mm,band_p95_se_mm"
    ));
    // Beside the table, each cell's band split over σ and the parameters.
    let shares = std::fs::read_to_string(out.join("sensitivities.md")).unwrap();
    assert_eq!(
        shares
            .lines()
            .filter(|l| l.starts_with("| scaglia2010"))
            .count(),
        8
    );
    assert!(shares.contains("| sigma |") && shares.contains("dynamics.pwm_per_unit"));
    assert!(
        rows[0]["band_shares"].as_array().unwrap().len() == 9,
        "{}",
        rows[0]
    );
    // report.html carries the same split, a row per cell.
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    let section = &page[page
        .find("id=\"sensitivities\"")
        .expect("sensitivities section")..];
    assert_eq!(section.matches("<td>scaglia2010</td>").count(), 8);
    assert!(section.contains("<th>sigma</th>"));
    // The figure's lines are the bands' medians, and its caption says so.
    let svg = std::fs::read_to_string(out.join("max_error.svg")).unwrap();
    assert!(svg.contains("posterior predictive"), "caption");
    // Resumed with another posterior, the sweep runs its points again.
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    small(&other, "9", "200", &["--samples", "8"]);
    let o = circle_sweep(
        &other.join("posterior.json"),
        &out,
        &["--vref", "0.1", "--samples", "4"],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("4 done, 0 failed, 0 already done"),
        "{stderr}"
    );
    // Four runs a cell are too few to split: no split is left beside the new table.
    assert!(!out.join("sensitivities.md").exists());
    // A file that is not a posterior is bad input.
    let o = tracksim(&[
        "sweep",
        "circle",
        "--posterior",
        out.join("table.csv").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `sweep --budget` of the circle at samples of `posterior` into `out`: its budget.md,
/// which it also printed, after a clean exit.
fn budget_at(posterior: &Path, out: &Path, extra: &[&str]) -> String {
    let o = circle_sweep(posterior, out, &[&["--budget"], extra].concat());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    let text = std::fs::read_to_string(out.join("budget.md")).unwrap();
    assert_eq!(String::from_utf8_lossy(&o.stdout), text);
    text
}

#[test]
fn a_budget_with_a_posterior_has_the_bands_split_beside_the_mechanisms() {
    let dir = scratch("uncertainty", "budget");
    small(&dir, "5", "200", &["--samples", "8"]);
    let out = dir.join("budget-sweep");
    let text = budget_at(
        &dir.join("posterior.json"),
        &out,
        &["--vref", "0.3", "--samples", "8"],
    );
    // The mechanisms' table first, as without a posterior ...
    let all_on = text.lines().find(|l| l.starts_with("| all on |")).unwrap();
    let (head, posterior) = text.split_once("## At the posterior's samples").unwrap();
    assert!(head.contains(all_on) && head.contains("| all off |"));
    // ... then the band of the one cell, from its eight runs at posterior samples ...
    let band: Vec<f64> = posterior
        .lines()
        .find(|l| l.starts_with("| scaglia2010 | physics | 0.1 | 0.3 | ") && l.contains('/'))
        .unwrap()
        .split('|')
        .nth(5)
        .unwrap()
        .split('/')
        .map(|v| v.trim().parse().unwrap())
        .collect();
    assert!(
        band[0] <= band[1] && band[1] <= band[2] && band[0] > 0.0,
        "{band:?}"
    );
    let runs = std::fs::read_dir(out.join("budget").join("posterior").join("points"))
        .unwrap()
        .count();
    assert_eq!(runs, 8);
    // ... and its split over σ and the parameters.
    let shares = posterior
        .lines()
        .find(|l| l.starts_with("| scaglia2010 | physics | 0.1 | 0.3 |") && !l.contains('/'))
        .unwrap();
    assert_eq!(shares.split('|').count(), 4 + 9 + 2, "{shares}");
    // A shard's budget has the bands of its own cells, each from all its samples.
    for shard in ["0/2", "1/2"] {
        let out = dir.join(format!("shard-{}", &shard[..1]));
        let text = budget_at(
            &dir.join("posterior.json"),
            &out,
            &["--vref", "0.1:0.4:0.1", "--samples", "8", "--shard", shard],
        );
        let (head, posterior) = text.split_once("## At the posterior's samples").unwrap();
        let own: Vec<String> = head
            .lines()
            .next()
            .unwrap()
            .split("To ")
            .skip(1)
            .map(|c| {
                c.split(':')
                    .next()
                    .unwrap()
                    .replace(" s, ", " | ")
                    .replace(" m/s", "")
            })
            .collect();
        let banded: Vec<String> = posterior
            .lines()
            .filter(|l| l.starts_with("| scaglia2010 | physics |") && l.contains('/'))
            .map(|l| {
                l.split('|')
                    .skip(3)
                    .take(2)
                    .map(str::trim)
                    .collect::<Vec<_>>()
                    .join(" | ")
            })
            .collect();
        assert!(!own.is_empty());
        assert_eq!(own, banded, "{text}");
        assert!(!posterior.contains("No split"), "{posterior}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
