//! `[synthesis.robust]` on random and hostile settings of the quarter car: every spec ends in
//! a verified design or in a located error that names its cause (exit code 2), never in a
//! solver's status. The generator draws the keys of a robust design over the quarter car's
//! parameters (boxes from 1e-6 to 1e6 times the nominal value, fault effectiveness down to
//! 1e-12, energies and limits from 1e-300 to 1e300, W_k and actuator bandwidths), seeded and
//! deterministic; the fixtures in `tests/fixtures/robust/` are the cases an earlier,
//! longer run of the same generator found ending in Clarabel's `NumericalError`,
//! `InsufficientProgress` or `DualInfeasible` (README "Robust and constrained design",
//! "Random robust specs", for the long run).

use std::path::Path;
use std::process::Command;

const QUARTER: &str = "specs/quarter_car.toml";

/// A small deterministic generator (64-bit LCG, the high bits): the corpus is the same on
/// every machine.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[((self.next() * items.len() as f64) as usize).min(items.len() - 1)]
    }
}

/// The quarter car's text up to its `[synthesis.robust]`, and a random robust design for it.
fn random_spec(base: &str, rng: &mut Lcg) -> String {
    let head = &base[..base.find("[synthesis.robust]").unwrap()];
    let numbers = [
        "0", "1e-9", "1e-300", "0.5", "1", "3000", "1e9", "1e300", "-1", "0.25", "1e-4", "4.5e-4",
        "10",
    ];
    let nominal = [
        ("m_s", 300.0),
        ("m_u", 40.0),
        ("k_s", 20000.0),
        ("c_s", 1500.0),
        ("k_t", 190000.0),
    ];
    // Draws of their own (the main sequence stays as it was): tyre damping brings the road's
    // rate into w (the heights, then their rates), and the velocity road filters it.
    let mut side = Lcg(rng.0.rotate_left(17) ^ 0xda7a);
    let head = if side.next() < 0.3 {
        let c_t = side.pick(&["50", "150", "1e4"]);
        head.replacen("c_t = { value = 0,", &format!("c_t = {{ value = {c_t},"), 1)
    } else {
        head.to_string()
    };
    let mut s = format!("{head}[synthesis.robust]\n");
    if rng.next() < 0.5 {
        s += "energy_from = \"bump\"\n";
    } else {
        s += &format!("energy = {}\n", rng.pick(&numbers));
    }
    if side.next() < 0.3 {
        s += "road = \"velocity\"\ncutoff_wavenumber = 0.05\n";
    }
    if rng.next() < 0.4 {
        s += "wk = [\"body_acc\"]\n";
    }
    if rng.next() < 0.4 {
        s += &format!("actuator_bandwidth = {{ f = {} }}\n", rng.pick(&numbers));
    }
    if rng.next() < 0.7 {
        s += &format!(
            "[synthesis.robust.output_weights]\ntyre_defl = {}\n",
            rng.pick(&["0", "0", "1"])
        );
    }
    s += "[synthesis.robust.parameters]\n";
    let mut names: Vec<(&str, f64)> = nominal.to_vec();
    let count = 1 + (rng.next() * 3.0) as usize;
    for _ in 0..count.min(3) {
        let i = (rng.next() * names.len() as f64) as usize % names.len();
        let (name, value) = names.remove(i);
        let low = value * rng.pick(&[1e-6, 0.01, 0.5, 0.9, 0.999999, 1.0]);
        let high = value * rng.pick(&[1.0, 1.0000001, 1.2, 2.0, 10.0, 1e6]);
        s += &format!("{name} = [{low:?}, {high:?}]\n");
    }
    if rng.next() < 0.7 {
        s += &format!(
            "[synthesis.robust.faults]\nmay_fail = [\"f\"]\neffectiveness = {}\n",
            rng.pick(&["0", "0.5", "1", "1e-12", "0.999"])
        );
        if rng.next() < 0.5 {
            s += &format!("at_once = {}\n", rng.pick(&["0", "1", "2"]));
        }
    }
    let limits = (rng.next() * 4.0) as usize;
    for _ in 0..limits {
        let kind = rng.pick(&[
            "travel = \"suspension\"",
            "control = \"f\"",
            "output = \"body_acc\"",
            "output = \"susp_defl\"",
        ]);
        let kind = if side.next() < 0.2 {
            "tyre_load = \"tyre\""
        } else {
            kind
        };
        s += &format!(
            "[[synthesis.robust.limits]]\n{kind}\nlimit = {}\n",
            rng.pick(&numbers)
        );
    }
    s
}

/// `ridegen synth` on `text` (written to `dir/name`): Ok, or the located error it ended in.
fn synth(dir: &Path, name: &str, text: &str) -> Result<(), String> {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .arg("synth")
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    match out.status.code() {
        Some(0) => Ok(()),
        Some(2) => Err(stderr),
        other => panic!("{name}: exit {other:?}, {stderr}\n--- spec ---\n{text}"),
    }
}

/// An error the user can act on: located in the spec, and not a solver's raw status.
fn assert_clear(name: &str, path_prefix: &str, stderr: &str, text: &str) {
    let first = stderr.lines().next().unwrap_or("");
    let located = first
        .strip_prefix(&format!("error: {path_prefix}"))
        .and_then(|rest| rest.strip_prefix(':'))
        .and_then(|rest| rest.split_once(':'))
        .is_some_and(|(line, rest)| {
            line.parse::<usize>().is_ok()
                && rest
                    .split_once(':')
                    .is_some_and(|(col, _)| col.parse::<usize>().is_ok())
        });
    assert!(
        located,
        "{name}: not located: {first}\n--- spec ---\n{text}"
    );
    for raw in [
        "did not solve the LMI problem",
        "LMI problem is infeasible (Clarabel",
        "LMI problem is unbounded (Clarabel",
        "iterations",
        "panicked",
    ] {
        assert!(
            !stderr.contains(raw),
            "{name}: a solver's status, not a cause: {first}\n--- spec ---\n{text}"
        );
    }
}

/// The cases the long run found, each a verified design or a clear, located error.
#[test]
fn the_corpus_failures_end_in_a_design_or_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut fixtures: Vec<_> = std::fs::read_dir("tests/fixtures/robust")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    fixtures.sort();
    assert!(fixtures.len() >= 10, "{fixtures:?}");
    for path in fixtures {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&path).unwrap();
        let written = dir.path().join(&name);
        if let Err(stderr) = synth(dir.path(), &name, &text) {
            assert_clear(&name, &written.to_string_lossy(), &stderr, &text);
        }
    }
}

/// A few dozen random robust designs of the quarter car (seeded): each a verified design
/// or a clear, located error.
#[test]
fn random_robust_specs_end_in_a_design_or_a_clear_error() {
    let base = std::fs::read_to_string(QUARTER).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Lcg(0x5eed_0013);
    let (mut designed, mut refused) = (0, 0);
    for i in 0..30 {
        let text = random_spec(&base, &mut rng);
        let name = format!("random_{i}.toml");
        let written = dir.path().join(&name);
        match synth(dir.path(), &name, &text) {
            Ok(()) => designed += 1,
            Err(stderr) => {
                assert_clear(&name, &written.to_string_lossy(), &stderr, &text);
                refused += 1;
            }
        }
    }
    // The generator reaches both outcomes (else it tests nothing of one of them).
    assert!(
        designed > 0 && refused > 0,
        "{designed} designed, {refused} refused"
    );
}
