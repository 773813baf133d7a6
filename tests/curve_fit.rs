//! Fits of whole measured force curves (docs/physics.md, "Fitting whole force curves"): curves
//! made here by closed forms that share nothing with the engine (JKR's P(A), Δ(A); the
//! meniscus's contact branch P(A) = A³ − (π/2)λA²t², Δ = A² with λA²h(t) = 2, by bisection),
//! noise-free parameters given back to 1e-6 from starts 30 % off, the coverage of the 2-s.e.
//! interval over 200 noisy curves, a curve without a segment column and with a tilted baseline,
//! a joint fit of 5 humidities with offsets per curve, and bad data refused with exit code 2.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use pulloff::models::Conditions;
use serde_json::{json, Value};

fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo) > 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == f_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The sphere: R = 50 nm, E = 1 GPa, ν = 0.3, water at 300 K, θ, RH.
fn conditions(rh: f64, theta: f64) -> Conditions {
    let mut c = Conditions::paper_sphere(rh);
    c.liquid.contact_angle_deg = theta;
    c
}

/// A model's contact branch in Maugis units: P(A), Δ(A) and Z̄ at which the free approach
/// snaps in (0 for JKR, −z̄ for the meniscus).
struct Branch {
    p: Box<dyn Fn(f64) -> f64>,
    delta: Box<dyn Fn(f64) -> f64>,
    snap_in: f64,
}

fn jkr() -> Branch {
    Branch {
        p: Box::new(|a: f64| a.powi(3) - 6f64.sqrt() * a.powf(1.5)),
        delta: Box::new(|a: f64| a * a - 2.0 / 3.0 * (6.0 * a).sqrt()),
        snap_in: 0.0,
    }
}

fn h(t: f64) -> f64 {
    if t < 0.1 {
        let s = t * t;
        t * s * (4.0 / 3.0 - s * (8.0 / 15.0 - s * (12.0 / 35.0 - s * 16.0 / 63.0)))
    } else {
        t - (1.0 - t * t) * t.atan()
    }
}

fn meniscus(lambda: f64) -> Branch {
    Branch {
        p: Box::new(move |a: f64| {
            let t = bisect(|t| lambda * a * a * h(t) - 2.0, 1e-12, 1e12);
            a * a * a - 0.5 * PI * lambda * a * a * t * t
        }),
        delta: Box::new(|a: f64| a * a),
        snap_in: -2.0 / (PI * lambda),
    }
}

/// A measured point (SI, data frame).
#[derive(Clone, Copy)]
struct Point {
    z: f64,
    f: f64,
    retract: bool,
}

/// A cycle under spring k (N/m) to trigger force `trigger` (N), `n` points per side evenly in
/// Z from half the cycle's span below the snap-off to the top: the free approach, the snap-in at
/// Z̄ = `snap_in` onto the stable branch, the retract down the branch to the fold of Z̄ (its
/// jump) and free beyond. Shifted by (`z0`, `f0`) with a baseline `slope`·(Z − z0).
fn cycle(
    c: &Conditions,
    b: &Branch,
    k: f64,
    trigger: f64,
    n: usize,
    (z0, f0, slope): (f64, f64, f64),
) -> Vec<Point> {
    let u = c.derive().unwrap().units;
    let kbar = k * u.approach / u.force;
    let z = |a: f64| (b.delta)(a) + (b.p)(a) / kbar;
    let a_top = bisect(|a| (b.p)(a) - trigger / u.force, 1e-9, 100.0);
    // The fold of Z̄ on the branch: its least value, on a log grid of A, then golden sections.
    let grid: Vec<f64> = (0..=2000)
        .map(|i| a_top * 1e-4f64.powf(1.0 - f64::from(i) / 2000.0))
        .collect();
    let m = (1..grid.len() - 1)
        .min_by(|&i, &j| z(grid[i]).total_cmp(&z(grid[j])))
        .unwrap();
    assert!(
        z(grid[m]) < z(grid[m - 1]) && z(grid[m]) < z(grid[m + 1]),
        "a fold inside"
    );
    let (mut lo, mut hi) = (grid[m - 1], grid[m + 1]);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if z(x1) < z(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    let a_fold = 0.5 * (lo + hi);
    let (z_off, z_top) = (z(a_fold), z(a_top));
    let lo = z_off - 0.5 * (z_top - z_off);
    let mut points = Vec::new();
    for retract in [false, true] {
        for i in 0..n {
            let t = i as f64 / (n - 1) as f64;
            let zz = if retract {
                z_top - t * (z_top - lo)
            } else {
                lo + t * (z_top - lo)
            };
            let edge = if retract { z_off } else { b.snap_in };
            let p = if zz < edge {
                0.0
            } else {
                (b.p)(bisect(|a| z(a) - zz, a_fold, a_top * 1.01))
            };
            let zd = zz * u.approach + z0;
            points.push(Point {
                z: zd,
                f: p * u.force + f0 + slope * (zd - z0),
                retract,
            });
        }
    }
    points
}

fn csv(points: &[Point], segment: bool, rh: Option<f64>) -> String {
    let mut out = String::from("piezo_m,force_N");
    if segment {
        out.push_str(",segment");
    }
    if rh.is_some() {
        out.push_str(",relative_humidity");
    }
    out.push('\n');
    for p in points {
        write!(out, "{:?},{:?}", p.z, p.f).unwrap();
        if segment {
            out.push_str(if p.retract { ",retract" } else { ",approach" });
        }
        if let Some(rh) = rh {
            write!(out, ",{rh:?}").unwrap();
        }
        out.push('\n');
    }
    out
}

fn pulloff(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pulloff"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("pulloff-curve-fit-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A scene fitting `model` to the CSV `data` in `dir` under k, with `parameters`; the scene's
/// own values from `start`.
fn scene(start: &Conditions, model: &str, k: f64, parameters: Value) -> Value {
    json!({
        "name": "curve-fit",
        "sphere": {"radius": start.sphere.radius, "youngs_modulus": start.sphere.youngs_modulus,
                   "poisson_ratio": start.sphere.poisson_ratio},
        "liquid": {"contact_angle_deg": start.liquid.contact_angle_deg},
        "relative_humidity": start.relative_humidity,
        "model": {"kind": model},
        "studies": [{"kind": "fit", "observable": {"stiffness": k, "quantity": "force_curve"},
                     "data": "curve.csv", "parameters": parameters}],
        "plots": [{"kind": "fit", "file": "fit.svg"}]
    })
}

/// Runs `scene` in `dir` (its data already there): the first run's curve_fit record.
fn run(dir: &Path, scene: &Value) -> Value {
    std::fs::write(dir.join("scene.json"), scene.to_string()).unwrap();
    let o = pulloff(&["run", "scene.json", "--out", "out"], dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(dir.join("out/results.json")).unwrap();
    assert!(!text.contains("NaN"));
    let results: Value = serde_json::from_str(&text).unwrap();
    assert!(dir.join("out/fit.svg").exists());
    assert!(dir.join("out/fit_jkr.csv").exists() || dir.join("out/fit_meniscus.csv").exists());
    results["runs"][0]["curve_fit"].clone()
}

fn close(record: &Value, name: &str, truth: f64, tol: f64) {
    let v = record["parameters"][name]["value"].as_f64().unwrap();
    assert!(
        (v - truth).abs() <= tol * truth.abs(),
        "{name} = {v}, truth {truth}: relative error {:e}",
        (v - truth).abs() / truth.abs()
    );
}

fn offset(record: &Value, curve: usize, name: &str) -> f64 {
    record["curves"][curve][name]["value"].as_f64().unwrap()
}

#[test]
fn a_noise_free_jkr_curve_gives_back_theta_e_and_its_offsets_from_starts_30_percent_off() {
    let dir = scratch("jkr");
    let truth = conditions(0.5, 30.0);
    let (z0, f0) = (3e-9, 5e-10);
    let points = cycle(&truth, &jkr(), 1.0, 2e-8, 1000, (z0, f0, 0.0));
    std::fs::write(dir.join("curve.csv"), csv(&points, true, None)).unwrap();
    let mut start = truth;
    start.liquid.contact_angle_deg = 39.0;
    start.sphere.youngs_modulus = 0.7e9;
    let parameters = json!({
        "contact_angle_deg": {"min": 0, "max": 89},
        "youngs_modulus": {"min": 1e8, "max": 1e10},
        "z_offset": {}, "force_offset": {}
    });
    let r = run(&dir, &scene(&start, "jkr", 1.0, parameters));
    close(&r, "contact_angle_deg", 30.0, 1e-6);
    close(&r, "youngs_modulus", 1e9, 1e-6);
    assert!((offset(&r, 0, "z_offset") - z0).abs() < 1e-6 * z0);
    assert!((offset(&r, 0, "force_offset") - f0).abs() < 1e-6 * f0);
    assert_eq!(r["converged"], true);
    assert_eq!(r["curves"][0]["baseline_slope"]["fitted"], false);
    // The adhesion is the model's most tensile retract force: JKR's fold of Z̄ under this spring,
    // against the data's own minimum.
    let measured = points
        .iter()
        .map(|p| p.f - f0)
        .fold(f64::INFINITY, f64::min);
    let adhesion = r["curves"][0]["adhesion_force"].as_f64().unwrap();
    assert!(
        (adhesion - measured).abs() < 1e-3 * measured.abs(),
        "{adhesion} {measured}"
    );
    // λ of the fitted values and its regime.
    let lambda = r["curves"][0]["maugis_parameter"].as_f64().unwrap();
    let expected = truth.derive().unwrap().lambda;
    assert!((lambda - expected).abs() < 1e-5 * expected);
    assert_eq!(r["curves"][0]["regime"], "Maugis-Dugdale");
}

/// Bounds that span decades (E from 1 kPa to 10 TPa, as a user unsure of the material gives
/// them) are searched in log space: a soft sphere's E = 3e7 Pa, three hundred-thousandths of the
/// way up the linear range, is found as well as with tight bounds, and is not taken for "at a
/// bound" (which the linear map's 1e-5 of the range did: 1e8 Pa), so its standard error is given
/// as the tight fit's is.
#[test]
fn bounds_spanning_decades_find_a_soft_sphere_and_give_its_standard_error() {
    let mut truth = conditions(0.5, 30.0);
    truth.sphere.youngs_modulus = 3e7;
    let points = cycle(&truth, &jkr(), 1.0, 2e-8, 1000, (0.0, 0.0, 0.0));
    let mut start = truth;
    start.sphere.youngs_modulus = 1e8;
    let mut fits = Vec::new();
    for (name, lo, hi) in [("tight", 1e7, 1e8 * 1.5), ("decades", 1e3, 1e13)] {
        let dir = scratch(&format!("decades-{name}"));
        std::fs::write(dir.join("curve.csv"), csv(&points, true, None)).unwrap();
        let parameters = json!({
            "contact_angle_deg": {"min": 0, "max": 89},
            "youngs_modulus": {"min": lo, "max": hi},
            "z_offset": {}, "force_offset": {}
        });
        let r = run(&dir, &scene(&start, "jkr", 1.0, parameters));
        close(&r, "youngs_modulus", 3e7, 1e-6);
        close(&r, "contact_angle_deg", 30.0, 1e-6);
        assert_eq!(r["converged"], true, "{name}");
        let warnings = r["warnings"].to_string();
        assert!(!warnings.contains("sits at a bound"), "{name}: {warnings}");
        fits.push(r["parameters"]["youngs_modulus"].clone());
    }
    // Noise-free data: the standard errors come from the residuals' own scatter, tiny but given
    // in both.
    for f in &fits {
        let se = f["standard_error"].as_f64();
        assert!(se.is_some_and(|e| e > 0.0 && e < 1e-6 * 3e7), "{fits:?}");
    }
}

#[test]
fn a_noise_free_meniscus_curve_gives_back_theta_and_its_offsets() {
    let dir = scratch("meniscus");
    let truth = conditions(0.3, 20.0);
    let lambda = truth.derive().unwrap().lambda;
    let (z0, f0) = (-4e-9, -2e-10);
    let points = cycle(&truth, &meniscus(lambda), 0.5, 2e-8, 800, (z0, f0, 0.0));
    std::fs::write(dir.join("curve.csv"), csv(&points, true, None)).unwrap();
    let mut start = truth;
    start.liquid.contact_angle_deg = 26.0;
    let parameters = json!({
        "contact_angle_deg": {"min": 0, "max": 89}, "z_offset": {}, "force_offset": {}
    });
    let r = run(&dir, &scene(&start, "meniscus", 0.5, parameters));
    close(&r, "contact_angle_deg", 20.0, 1e-6);
    assert!((offset(&r, 0, "z_offset") - z0).abs() < 1e-6 * z0.abs());
    assert!((offset(&r, 0, "force_offset") - f0).abs() < 1e-6 * f0.abs());
}

#[test]
fn a_curve_without_a_segment_column_and_with_a_tilted_baseline() {
    let dir = scratch("tilt");
    let truth = conditions(0.5, 30.0);
    let (z0, f0, slope) = (2e-9, 1e-10, 0.004);
    let points = cycle(&truth, &jkr(), 1.0, 2e-8, 600, (z0, f0, slope));
    // Without the segment column the largest Z splits the curve: the approach rises to it.
    std::fs::write(dir.join("curve.csv"), csv(&points, false, None)).unwrap();
    let mut start = truth;
    start.liquid.contact_angle_deg = 39.0;
    let parameters = json!({
        "contact_angle_deg": {"min": 0, "max": 89},
        "z_offset": {}, "force_offset": {}, "baseline_slope": {}
    });
    let r = run(&dir, &scene(&start, "jkr", 1.0, parameters));
    close(&r, "contact_angle_deg", 30.0, 1e-6);
    assert!((offset(&r, 0, "baseline_slope") - slope).abs() < 1e-6 * slope);
    assert!((offset(&r, 0, "z_offset") - z0).abs() < 1e-6 * z0);
}

#[test]
fn five_humidities_fitted_jointly_each_with_its_own_offsets() {
    let dir = scratch("joint");
    let mut text = String::from("piezo_m,force_N,segment,relative_humidity\n");
    let mut truths = Vec::new();
    for (i, rh) in [0.1, 0.3, 0.5, 0.7, 0.9].into_iter().enumerate() {
        let truth = conditions(rh, 20.0);
        let lambda = truth.derive().unwrap().lambda;
        let (z0, f0) = (1e-9 * i as f64 - 2e-9, 1e-10 * (i as f64 - 2.0));
        truths.push((z0, f0));
        let points = cycle(&truth, &meniscus(lambda), 0.5, 2e-8, 300, (z0, f0, 0.0));
        let rows = csv(&points, true, Some(rh));
        text.push_str(rows.split_once('\n').unwrap().1);
    }
    std::fs::write(dir.join("curve.csv"), text).unwrap();
    let mut start = conditions(0.5, 26.0);
    start.relative_humidity = 0.5;
    let parameters = json!({
        "contact_angle_deg": {"min": 0, "max": 89}, "z_offset": {}, "force_offset": {}
    });
    let r = run(&dir, &scene(&start, "meniscus", 0.5, parameters));
    close(&r, "contact_angle_deg", 20.0, 1e-6);
    assert_eq!(r["curves"].as_array().unwrap().len(), 5);
    assert_eq!(r["order"].as_array().unwrap().len(), 11);
    for (i, (z0, f0)) in truths.iter().enumerate() {
        assert!(
            (offset(&r, i, "z_offset") - z0).abs() < 1e-6 * 1e-9,
            "curve {i}"
        );
        assert!(
            (offset(&r, i, "force_offset") - f0).abs() < 1e-6 * 1e-10,
            "curve {i}"
        );
    }
}

/// A seeded standard normal (SplitMix64 and Box–Muller), written here.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (((z ^ (z >> 31)) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

/// Fits θ, z_offset and force_offset of JKR to a noisy cycle under k made from `clean` (its
/// points, noise σ in F and σ/k in Z drawn from `normal`): θ, its standard error and the warnings.
fn noisy_fit(clean: &[Point], k: f64, sigma: f64, normal: &mut Normal) -> (f64, f64, Vec<String>) {
    let rows: Vec<Value> = clean
        .iter()
        .map(|p| {
            json!({"piezo_m": p.z + sigma / k * normal.next(),
                   "force_N": p.f + sigma * normal.next(),
                   "segment": if p.retract { "retract" } else { "approach" }, "sigma_N": sigma})
        })
        .collect();
    let mut s = scene(
        &conditions(0.5, 36.0),
        "jkr",
        k,
        json!({"contact_angle_deg": {"min": 0, "max": 89}, "z_offset": {}, "force_offset": {}}),
    );
    s["studies"][0]["data"] = Value::Array(rows);
    s["plots"] = json!([]);
    let scene = pulloff::scene::parse(&s.to_string()).unwrap();
    let mut fitted = None;
    let _ = pulloff::scene::run_each(&scene, &mut |record| {
        if let Ok(pulloff::scene::RunData::Fit(f)) = record.result {
            let p = f.result.parameters[0];
            fitted = Some((p.value, p.standard_error, f.result.warnings));
        }
        ControlFlow::Continue(())
    });
    fitted.expect("a fit")
}

#[test]
fn the_two_standard_error_interval_covers_the_truth_in_90_to_99_percent_of_200_noisy_curves() {
    // Noise σ = 0.2 nN in F and σ/k in Z (the residual's model of the noise), given per row,
    // under 10 N/m: θ is then told by the whole contact branch, a regular least-squares problem.
    let truth = conditions(0.5, 30.0);
    let (k, sigma) = (10.0, 2e-10);
    let clean = cycle(&truth, &jkr(), k, 2e-8, 300, (0.0, 0.0, 0.0));
    let mut normal = Normal(7);
    let mut covered = 0;
    for _ in 0..200 {
        let (theta, se, warnings) = noisy_fit(&clean, k, sigma, &mut normal);
        assert!(warnings.is_empty(), "{warnings:?}");
        if (theta - 30.0).abs() <= 2.0 * se {
            covered += 1;
        }
    }
    let coverage = f64::from(covered) / 200.0;
    assert!((0.9..=0.99).contains(&coverage), "coverage {coverage}");
    // Under 1 N/m most of what the curve says of θ comes from the few points at the snap-off's
    // tip (there the interval held θ in only 85 % of such curves): a warning says so.
    let soft = cycle(&truth, &jkr(), 1.0, 2e-8, 300, (0.0, 0.0, 0.0));
    let (_, _, warnings) = noisy_fit(&soft, 1.0, sigma, &mut normal);
    assert!(
        warnings
            .iter()
            .any(|w| w.starts_with("contact_angle_deg: ") && w.contains("10 points")),
        "{warnings:?}"
    );
}

/// `pulloff check` of a scene whose data are `rows` (CSV text): its exit code and stderr.
fn check(name: &str, rows: &str) -> (Option<i32>, String) {
    let dir = scratch(name);
    std::fs::write(dir.join("curve.csv"), rows).unwrap();
    let s = scene(
        &conditions(0.5, 30.0),
        "jkr",
        1.0,
        json!({"contact_angle_deg": {"min": 0, "max": 89}, "z_offset": {}}),
    );
    std::fs::write(dir.join("scene.json"), s.to_string()).unwrap();
    let o = pulloff(&["run", "scene.json", "--out", "out"], &dir);
    assert!(!dir.join("out").exists(), "no output for bad data");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn bad_data_exit_2_naming_the_row_or_the_reason() {
    let truth = conditions(0.5, 30.0);
    let good = csv(
        &cycle(&truth, &jkr(), 1.0, 2e-8, 40, (0.0, 0.0, 0.0)),
        true,
        None,
    );
    let lines: Vec<&str> = good.lines().collect();
    // A non-finite force on line 5.
    let mut bad = lines.clone();
    let nan = format!("{},NaN,approach", lines[4].split(',').next().unwrap());
    bad[4] = &nan;
    let (code, err) = check("nan", &(bad.join("\n") + "\n"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("line 5") && err.contains("force_N"), "{err}");
    // Unsorted: an approach row after the retract began.
    let mut bad = lines.clone();
    let moved = bad.remove(3);
    bad.push(moved);
    let (code, err) = check("unsorted", &(bad.join("\n") + "\n"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("unsorted") && err.contains("line 81"), "{err}");
    // One segment only.
    let approach: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| !l.ends_with("retract"))
        .collect();
    let (code, err) = check("one", &(approach.join("\n") + "\n"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("one segment only"), "{err}");
    // Too few points.
    let few: Vec<&str> = lines
        .iter()
        .copied()
        .enumerate()
        .filter(|(i, _)| *i == 0 || (35..45).contains(i))
        .map(|(_, l)| l)
        .collect();
    let (code, err) = check("few", &(few.join("\n") + "\n"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("too few points"), "{err}");
    // No contact: the force never leaves the baseline.
    let flat: String = std::iter::once("piezo_m,force_N,segment".to_string())
        .chain((0..40).map(|i| {
            let (z, seg) = if i < 20 {
                (i as f64 * 1e-10, "approach")
            } else {
                ((39 - i) as f64 * 1e-10, "retract")
            };
            format!("{z:?},{:?},{seg}", 1e-12 * ((i * 7) % 5) as f64)
        }))
        .collect::<Vec<_>>()
        .join("\n");
    let (code, err) = check("flat", &(flat + "\n"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("no contact"), "{err}");
    // An unknown segment.
    let odd = good.replacen("approach", "approch", 1);
    let (code, err) = check("segment", &odd);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("approach or retract") && err.contains("line 2"),
        "{err}"
    );
}

#[test]
fn what_a_curve_cannot_tell_is_said() {
    // A contact far stiffer than the cantilever (E = 150 GPa under 0.1 N/m): the slope at the
    // top is the cantilever's, and E is told only by the adhesion and the jumps.
    let dir = scratch("stiff");
    let mut truth = conditions(0.5, 30.0);
    truth.sphere.youngs_modulus = 1.5e11;
    let points = cycle(&truth, &jkr(), 0.1, 5e-9, 400, (1e-9, 0.0, 0.0));
    std::fs::write(dir.join("curve.csv"), csv(&points, true, None)).unwrap();
    let mut start = truth;
    start.sphere.youngs_modulus = 1e11;
    let parameters = json!({
        "contact_angle_deg": {"min": 0, "max": 89},
        "youngs_modulus": {"min": 1e10, "max": 1e12}, "z_offset": {}, "force_offset": {}
    });
    let r = run(&dir, &scene(&start, "jkr", 0.1, parameters));
    let warnings = r["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("stiffer than the cantilever")),
        "{warnings:?}"
    );
    // A baseline tilted by 4 mN/m left out of the fit: the model misses the curve, said with the
    // far approach's scatter.
    let dir = scratch("misfit");
    let truth = conditions(0.5, 30.0);
    let points = cycle(&truth, &jkr(), 1.0, 2e-8, 400, (0.0, 0.0, 0.004));
    std::fs::write(dir.join("curve.csv"), csv(&points, true, None)).unwrap();
    let parameters = json!({"contact_angle_deg": {"min": 0, "max": 89}, "z_offset": {}});
    let r = run(&dir, &scene(&truth, "jkr", 1.0, parameters));
    let warnings = r["warnings"].as_array().unwrap();
    assert!(
        warnings.iter().any(|w| w
            .as_str()
            .unwrap()
            .starts_with("the model misses the curve")),
        "{warnings:?}"
    );
}

#[test]
fn a_model_without_a_path_and_a_vanishing_sigma_are_refused_at_check() {
    let dir = scratch("grobelny");
    let truth = conditions(0.5, 30.0);
    let points = cycle(&truth, &jkr(), 1.0, 2e-8, 40, (0.0, 0.0, 0.0));
    std::fs::write(dir.join("curve.csv"), csv(&points, true, None)).unwrap();
    let mut s = scene(&truth, "grobelny", 1.0, json!({"z_offset": {}}));
    std::fs::write(dir.join("scene.json"), s.to_string()).unwrap();
    let o = pulloff(&["check", "scene.json"], &dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("studies[0].observable") && err.contains("grobelny"),
        "{err}"
    );
    // σ of 1e-300 N on a curve of tens of nN.
    let rows: Vec<Value> = points
        .iter()
        .map(|p| {
            json!({"piezo_m": p.z, "force_N": p.f, "sigma_N": 1e-300,
                        "segment": if p.retract { "retract" } else { "approach" }})
        })
        .collect();
    s["model"] = json!({"kind": "jkr"});
    s["studies"][0]["data"] = Value::Array(rows);
    std::fs::write(dir.join("scene.json"), s.to_string()).unwrap();
    let o = pulloff(&["check", "scene.json"], &dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("data[0].sigma_N") || err.contains("data[0] column sigma_N"),
        "{err}"
    );
}

#[test]
fn sigint_stops_a_long_curve_fit_with_nothing_written() {
    // 400,000 points (a fit of minutes): SIGINT a second in stops it, exit 130, no output.
    let dir = scratch("sigint");
    let truth = conditions(0.5, 30.0);
    let points = cycle(&truth, &jkr(), 1.0, 2e-8, 200_000, (0.0, 0.0, 0.0));
    std::fs::write(dir.join("curve.csv"), csv(&points, true, None)).unwrap();
    let s = scene(
        &conditions(0.5, 39.0),
        "jkr",
        1.0,
        json!({"contact_angle_deg": {"min": 0, "max": 89}, "z_offset": {}}),
    );
    std::fs::write(dir.join("scene.json"), s.to_string()).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_pulloff"))
        .args(["run", "scene.json", "--out", "out"])
        .current_dir(&dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(1));
    let pid = i32::try_from(child.id()).unwrap();
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let output = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted by signal 2") && !dir.join("out").exists(),
        "{err}"
    );
}
