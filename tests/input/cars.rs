//! Bad lines of cars (issue 17): each refused with exit code 2, naming the key.

use crate::common::cars::{MT2, STRIKING_LADING};
use crate::common::{assert_refused, edit};
use std::process::Command;

#[test]
fn bad_lines_of_cars_are_refused_naming_the_key() {
    let good = format!("{STRIKING_LADING}\n[draft_gear]\ncurves = \"{MT2}\"\n");
    let cases: [(&str, &str, &str, &str); 7] = [
        ("unknown car", "order = [\"test_car\", \"buffer\"]", "order = [\"test_car\", \"tank\"]", "consist.order"),
        (
            "car twice",
            "order = [\"test_car\", \"buffer\"]",
            "order = [\"test_car\", \"buffer\", \"test_car\"]",
            "consist.order",
        ),
        ("lading on a missing car", "on = \"test_car\"", "on = \"hopper\"", "lading.coil.on"),
        ("negative slack", "[consist]", "[coupler]\nslack_mm = -5.0\n[consist]", "coupler.slack_mm"),
        ("negative brake force", "brake_force_kn = 28.0", "brake_force_kn = -1.0", "car.buffer.brake_force_kn"),
        ("not faster", "brake_force_kn = 28.0", "brake_force_kn = 28.0\nspeed_kmh = 9.0", "car.test_car.speed_kmh"),
        (
            "impact after the last car",
            "impact_after = \"test_car\"",
            "impact_after = \"buffer\"",
            "consist.impact_after",
        ),
    ];
    for (case, from, to, key) in cases {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("bad.toml");
        std::fs::write(&path, edit(&good, from, to)).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_railimpact")).arg("params").arg(&path).output().unwrap();
        assert_refused(case, &out, &[key], &[]);
    }
}

/// Bad couplings (issue 29): an unknown kind, a cushioning unit's travel or preload <= 0, a
/// negative screw-coupling pretension, a buffer characteristic that would create energy or fall,
/// a tightened screw coupling with slack, a kind's key on another kind's table, and the adaptive
/// method with a cushioning unit: each refused with exit code 2, naming the key.
#[test]
fn bad_couplings_are_refused_naming_the_key() {
    let good = format!("{STRIKING_LADING}\n[draft_gear]\ncurves = \"{MT2}\"\n");
    let cushion = "[coupler]\nkind = \"cushioning\"\n[consist]";
    let buffers = "[coupler]\nkind = \"buffers\"\n[consist]";
    let cases: [(&str, &str, &str, &str); 9] = [
        ("unknown kind", "[consist]", "[coupler]\nkind = \"chain_link\"\n[consist]", "coupler.kind"),
        ("unit travel 0", "[consist]", &format!("{cushion}\n").replace("[consist]", "unit_travel_mm = 0.0\n[consist]"), "coupler.unit_travel_mm"),
        ("unit preload 0", "[consist]", &cushion.replace("[consist]", "unit_preload_kn = 0.0\n[consist]"), "coupler.unit_preload_kn"),
        ("negative pretension", "[consist]", &buffers.replace("[consist]", "screw_pretension_kn = -5.0\n[consist]"), "coupler.screw_pretension_kn"),
        ("buffer creates energy", "[consist]", &buffers.replace("[consist]", "buffer_absorption = -0.2\n[consist]"), "coupler.buffer_absorption"),
        ("buffer curve falls", "[consist]", &buffers.replace("[consist]", "buffer_energy_kj = 1.0\n[consist]"), "coupler.buffer_energy_kj"),
        ("another kind's key", "[consist]", &buffers.replace("[consist]", "unit_travel_mm = 250.0\n[consist]"), "coupler.unit_travel_mm"),
        ("adaptive with a unit", "[consist]", cushion, "solver.method"),
        (
            "tightened screw with slack",
            "[consist]",
            "[car.third]\nmass_t = 50.0\n[coupler]\nkind = \"buffers\"\nslack_mm = 10.0\nscrew_pretension_kn = 40.0\n[consist]",
            "coupler.screw_pretension_kn",
        ),
    ];
    for (case, from, to, key) in cases {
        let mut text = edit(&good, from, to);
        if case == "tightened screw with slack" {
            text = edit(&text, "order = [\"test_car\", \"buffer\"]", "order = [\"test_car\", \"buffer\", \"third\"]");
        }
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("bad.toml");
        std::fs::write(&path, text).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_railimpact")).arg("params").arg(&path).output().unwrap();
        assert_refused(case, &out, &[key], &[]);
    }
}
