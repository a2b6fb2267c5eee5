//! The `inchworm` command line: JSON outputs with the documented keys, files written, clear
//! errors with a non-zero exit status.

use std::process::Command;

fn inchworm(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_inchworm")).args(args).output().expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn shape_json_has_the_documented_keys() {
    let (ok, out, _) = inchworm(&["shape", "--voltages", "300,258,-1292,258,300", "--json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["peak_height_cm"].as_f64().unwrap() - 1.4129).abs() < 0.005);
    assert!((v["peak_s_cm"].as_f64().unwrap() - 25.0).abs() < 0.01);
    assert!((v["contraction_cm"].as_f64().unwrap() - 0.177).abs() < 0.002);
    assert_eq!(v["contacts"].as_array().unwrap().len(), 2);
    let w = v["weight_N"].as_f64().unwrap();
    let r = v["total_reaction_N"].as_f64().unwrap();
    assert!((w - r).abs() < 1e-9 * w);
}

#[test]
fn crawl_json_reports_cycles_clearance_and_collision() {
    let (ok, out, err) = inchworm(&["crawl", "--voltages", "520,520,-1500,520,520", "--cycles", "2", "--json"]);
    assert!(ok);
    assert!(err.contains("outside the robot's command limits"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let d = v["displacement_per_cycle_cm"].as_array().unwrap();
    assert_eq!(d.len(), 2);
    assert!((d[0].as_f64().unwrap() - 0.25).abs() < 0.01);
    assert!(v["min_clearance_cm"].is_null());
    assert_eq!(v["collided"], false);
    let roof = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/roofs/paper_step.toml");
    let (ok, out, _) = inchworm(&[
        "crawl",
        "--voltages",
        "300,258,-1292,258,300",
        "--cycles",
        "1",
        "--roof",
        roof,
        "--start-x-cm",
        "60",
        "--json",
    ]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["collided"], true);
    assert!(v["min_clearance_cm"].as_f64().unwrap() < 0.0);
}

#[test]
fn files_are_written() {
    let dir = std::env::temp_dir().join(format!("inchworm-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, svg) = (dir.join("s.csv"), dir.join("s.svg"));
    let (ok, _, _) = inchworm(&[
        "shape",
        "--voltages",
        "0,0,-1500,0,0",
        "--csv",
        csv.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(ok);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("s_cm,x_cm,height_cm") && text.lines().count() == 202);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let (ccsv, csvg) = (dir.join("c.csv"), dir.join("c.svg"));
    let (ok, _, _) = inchworm(&[
        "crawl",
        "--voltages",
        "520,520,-1500,520,520",
        "--cycles",
        "1",
        "--substeps",
        "2",
        "--csv",
        ccsv.to_str().unwrap(),
        "--svg",
        csvg.to_str().unwrap(),
    ]);
    assert!(ok);
    // One row per sub-step end (2 per phase), plus the ends of bisected sub-steps where the
    // contact that sticks switches; every phase ends at fraction 1.
    let text = std::fs::read_to_string(&ccsv).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert!(text.starts_with("cycle,phase,substep,fraction,v1"));
    assert!(rows.len() >= 5 * 2, "{text}");
    for phase in 1..=5 {
        let ends: Vec<&Vec<&str>> = rows.iter().filter(|r| r[1] == phase.to_string() && r[3] == "1").collect();
        assert_eq!(ends.len(), 1, "phase {phase}: {text}");
        assert_eq!(ends[0][2], "2");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_inputs_fail_with_clear_messages() {
    for (args, needle) in [
        (vec!["shape", "--voltages", "1,2"], "expected 5 values"),
        (vec!["shape", "--voltages", "1,nan,3,4,5"], "V2"),
        (vec!["shape", "--voltages", "1,x,3,4,5"], "`x` is not a number"),
        (vec!["shape", "--voltages", "0,0,0,0,0", "--robot", "/nonexistent/robot.toml"], "cannot read"),
        (vec!["crawl", "--cycles", "1"], "--voltages"),
        (vec!["crawl", "--voltages", "0,0,0,0,0", "--roof", "/nonexistent/roof.toml"], "/nonexistent/roof.toml"),
        (vec!["crawl", "--voltages", "0,0,0,0,0", "--gait", "/nonexistent/gait.toml"], "/nonexistent/gait.toml"),
    ] {
        let (ok, _, err) = inchworm(&args);
        assert!(!ok, "{args:?} should fail");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn every_subcommand_has_help() {
    for sub in ["shape", "crawl"] {
        let (ok, out, _) = inchworm(&[sub, "--help"]);
        assert!(ok && out.contains("--voltages"), "{out}");
    }
}

#[test]
fn synth_then_diagnose_names_the_effect_in_json_and_html() {
    let dir = std::env::temp_dir().join(format!("inchworm-cli-diag-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let (ok, out, err) = inchworm(&["synth", "--effect", "precurvature:kappa0_per_m=0.3", "--shots", "30", "--out", d]);
    assert!(ok, "{err}");
    assert!(out.contains("train.csv"), "{out}");
    let json = dir.join("d.json");
    let report = dir.join("report");
    let (ok, out, err) = inchworm(&[
        "diagnose",
        dir.join("train.csv").to_str().unwrap(),
        "--test",
        dir.join("test.csv").to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("selected      precurvature"), "{out}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in ["noise_floor_mm2", "base", "ranking", "selected", "after", "unexplained_structure"] {
        assert!(!v[key].is_null(), "JSON lacks {key}");
    }
    assert_eq!(v["ranking"][0]["effect"], "precurvature");
    assert!(v["ranking"][0]["params"]["kappa0_per_m"].as_f64().is_some());
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("precurvature"));
    // Forced in, the effect is refit and reported with its fitted value, marked forced, in
    // the text, the JSON and the report (not ranked: it is not a candidate).
    let (ok, out, err) = inchworm(&[
        "diagnose",
        dir.join("train.csv").to_str().unwrap(),
        "--test",
        dir.join("test.csv").to_str().unwrap(),
        "--add",
        "precurvature",
        "--effects",
        "camera",
        "--json",
        json.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let line = out.lines().find(|l| l.starts_with("forced        precurvature: kappa0_per_m=")).expect(&out);
    let value: f64 =
        line["forced        precurvature: kappa0_per_m=".len()..].split(' ').next().unwrap().parse().unwrap();
    assert!((value - 0.3).abs() < 0.015, "{line}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let fitted = &v["fitted"][0];
    assert_eq!((&fitted["effect"], &fitted["forced"]), (&"precurvature".into(), &true.into()), "{fitted}");
    assert!((fitted["params"]["kappa0_per_m"].as_f64().unwrap() - 0.3).abs() < 0.015, "{fitted}");
    assert!(v["ranking"].as_array().unwrap().iter().all(|r| r["forced"] == false && r["effect"] != "precurvature"));
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(html.contains("<tr><td>forced</td><td>precurvature</td><td>kappa0_per_m = "), "{html}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn diagnose_errors_name_the_problem() {
    let (ok, _, err) = inchworm(&["diagnose", "no/such/file.csv"]);
    assert!(!ok && err.contains("no/such/file.csv"), "{err}");
    let (ok, _, err) = inchworm(&["synth", "--effect", "gravity:g=2", "--out", "/tmp/x"]);
    assert!(!ok && err.contains("no effect 'gravity'") && err.contains("precurvature"), "{err}");
    let (ok, _, err) = inchworm(&["diagnose", "x.csv", "--add", "precurvature:kappa0_per_m=0..1"]);
    assert!(!ok && err.contains("is a range"), "{err}");
    let (ok, _, err) = inchworm(&["diagnose", "x.csv", "--effects", "precurvature,warp"]);
    assert!(!ok && err.contains("warp"), "{err}");
}

/// The repository's root (the crate is `env/`).
fn repository() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("env/ has a parent").to_path_buf()
}

#[test]
fn help_points_at_the_projects_own_docs() {
    for args in [
        vec!["--help"],
        vec!["shape", "--help"],
        vec!["crawl", "--help"],
        vec!["synth", "--help"],
        vec!["diagnose", "--help"],
    ] {
        let (ok, out, _) = inchworm(&args);
        assert!(ok, "{args:?}");
        for outside in ["MODEL.md", "FORMAT.md", "shared/"] {
            assert!(!out.contains(outside), "{args:?} points outside the repository ({outside}): {out}");
        }
        for path in named_repository_paths(&out) {
            assert!(repository().join(&path).is_file(), "{args:?} names {path}, which the repository lacks");
        }
    }
    let (_, top, _) = inchworm(&["--help"]);
    assert!(top.contains("docs/README.md"), "{top}");
}

/// Every `docs/….md` and `scenarios/….toml` path a text names.
fn named_repository_paths(text: &str) -> Vec<String> {
    text.split(|c: char| c.is_whitespace() || "(),;:`'".contains(c))
        .map(|w| w.trim_end_matches('.'))
        .filter(|w| {
            (w.starts_with("docs/") && w.ends_with(".md")) || (w.starts_with("scenarios/") && w.ends_with(".toml"))
        })
        .map(String::from)
        .collect()
}

#[test]
fn a_gait_that_is_neither_built_in_nor_a_file_lists_the_choices() {
    let (ok, _, err) = inchworm(&["crawl", "--voltages", "500,500,-1500,500,500", "--gait", "sideways"]);
    assert!(!ok);
    for needle in ["'sideways'", "`forward`", "`backward`", "docs/files.md", "scenarios/gaits/forward_at_limits.toml"] {
        assert!(err.contains(needle), "missing {needle}: {err}");
    }
}

#[test]
fn zero_cycles_fail_before_any_warning() {
    // 520 V is outside the default robot's +500 V limit: a run would warn about it.
    let (ok, _, err) = inchworm(&["crawl", "--voltages", "520,520,-1500,520,520", "--cycles", "0"]);
    assert!(!ok);
    assert!(err.contains("--cycles") && err.contains("at least 1"), "{err}");
    assert!(!err.contains("warning"), "warned before failing: {err}");
    let (ok, _, err) = inchworm(&["crawl", "--voltages", "520,520,-1500,520,520", "--cycles", "1"]);
    assert!(ok && err.contains("warning"), "the same voltages over one cycle should warn: {err}");
}

#[test]
fn the_example_gait_file_crawls_as_the_forward_gait_at_the_limits() {
    let file = repository().join("scenarios/gaits/forward_at_limits.toml");
    let crawl = |extra: &[&str]| {
        let mut args = vec!["crawl", "--cycles", "3", "--json"];
        args.extend_from_slice(extra);
        let (ok, out, err) = inchworm(&args);
        assert!(ok, "{extra:?}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
        (v["displacement_per_cycle_cm"].clone(), v["states_v"].clone(), err)
    };
    let (from_file, states, warnings) = crawl(&["--gait", file.to_str().expect("utf-8 path")]);
    let (built_in, built_in_states, _) = crawl(&["--voltages", "500,500,-1500,500,500"]);
    assert_eq!(states, built_in_states);
    assert_eq!(from_file, built_in);
    assert!(from_file[0].as_f64().expect("a stride") > 0.2, "{from_file}");
    assert!(!warnings.contains("warning"), "the example is inside the limits: {warnings}");
}
