"""The reference manoeuvre bags: regeneration, format, physics of the models."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rms_planner.manoeuvres.bagwriter import bag_content, compare_bag_content
from rms_planner.manoeuvres.generate import (
    generate_reference,
    load_generator_config,
    main,
    peaks,
    write_bags,
)
from rms_planner.manoeuvres.landing import modal_frequencies_hz
from rms_planner.manoeuvres.vehicle import lane_deviation_m
from rms_planner.reference_io import read_reference

ROOT = Path(__file__).resolve().parents[1]
BAGS = ROOT / "bags"
CONFIG = load_generator_config(ROOT / "config" / "manoeuvres.yaml")
SPECS = {s.name: s for s in CONFIG.manoeuvres}
NAMES = ("overtaking_10mps", "overtaking_18mps", "landing_impact")
G = 9.81


@pytest.fixture(scope="module")
def references():
    return {name: read_reference(BAGS / name) for name in NAMES}


def test_regeneration_equals_committed_bags(tmp_path: Path) -> None:
    written = write_bags(CONFIG, tmp_path)
    assert sorted(p.name for p, _ in written) == sorted(NAMES)
    for path, _ in written:
        diffs = compare_bag_content(bag_content(path), bag_content(BAGS / path.name))
        assert diffs == [], f"{path.name}: {diffs}"


def test_compare_detects_a_changed_parameter(tmp_path: Path) -> None:
    from dataclasses import replace

    from rms_planner.manoeuvres.generate import GeneratorConfig

    spec = SPECS["overtaking_10mps"]
    changed = replace(spec, params=replace(spec.params, lateral_offset_m=3.4))
    config = GeneratorConfig(
        CONFIG.epoch_ns, CONFIG.topic, CONFIG.frame_id, CONFIG.covariance, (changed,)
    )
    ((path, _),) = write_bags(config, tmp_path)
    diffs = compare_bag_content(bag_content(path), bag_content(BAGS / path.name))
    assert any("values differ" in d for d in diffs)


@pytest.mark.parametrize("name", NAMES)
def test_bag_format_rosbags_and_mcap_reader(name: str) -> None:
    bag = BAGS / name
    files = sorted(p.name for p in bag.iterdir())
    assert files == sorted([f"{name}.mcap", "metadata.yaml"])
    assert (bag / f"{name}.mcap").stat().st_size < 1_000_000
    content = bag_content(bag)
    assert content.msgtype == "sensor_msgs/msg/Imu"
    steps = np.diff(content.stamp_ns)
    assert np.all(steps == 12_000_000)
    np.testing.assert_array_equal(content.log_time_ns, content.stamp_ns)
    assert content.stamp_ns[0] == CONFIG.epoch_ns
    assert set(content.frame_ids) == {"occupant_head"}
    assert np.all(content.covariances[:, 0] == -1.0)  # orientation unknown
    var_w, var_f = 1.0e-4**2, 1.0e-3**2
    np.testing.assert_allclose(content.covariances[:, [9, 13, 17]], var_w)
    np.testing.assert_allclose(content.covariances[:, [18, 22, 26]], var_f)
    # Independent reader with CRC checks: foxglove's mcap + mcap_ros2.
    with (bag / f"{name}.mcap").open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = list(reader.iter_decoded_messages(topics=["/reference/imu"]))
    assert len(decoded) == content.stamp_ns.size
    schema, channel, message, imu = decoded[-1]
    assert schema.name == "sensor_msgs/msg/Imu"
    assert channel.message_encoding == "cdr"
    assert message.log_time == content.stamp_ns[-1]
    assert imu.linear_acceleration.z == content.values[-1, 9]


def test_durations(references) -> None:
    assert references["overtaking_10mps"].n_samples == 1001  # 12 s
    # 18 m/s: 110.5 m track / 18 m/s + 2 x 1 s, rounded up to 12 ms.
    assert references["overtaking_18mps"].n_samples == 680
    assert references["landing_impact"].n_samples == 584


def test_lane_change_peaks_and_symmetry(references) -> None:
    slow = peaks(references["overtaking_10mps"])
    fast = peaks(references["overtaking_18mps"])
    # 10 m/s: about 2 m/s^2 lateral, 11 deg/s yaw; 18 m/s: (18/10)^2 more lateral force.
    assert 1.5 < slow["peak_abs_f_y_mps2"] < 3.0
    assert 0.15 < slow["peak_abs_w_z_radps"] < 0.25
    assert fast["peak_abs_f_y_mps2"] > 3.0 * slow["peak_abs_f_y_mps2"]
    assert 6.0 < fast["peak_abs_f_y_mps2"] < 9.0  # below tyre adhesion (~1 g)
    f = references["overtaking_10mps"].specific_force_head
    # Straight and at rest attitude at both ends: +g along z.
    np.testing.assert_allclose(f[0], [0.0, 0.0, G], atol=1e-9)
    np.testing.assert_allclose(f[-1], [0.0, 0.0, G], atol=1e-3)
    for name in ("overtaking_10mps", "overtaking_18mps"):
        dev = lane_deviation_m(SPECS[name].params)
        for lane in ("entry", "offset", "exit"):
            assert dev[f"{lane}_deviation_m"] < dev[f"{lane}_margin_m"]


def test_10mps_track_is_centred() -> None:
    _, info = generate_reference(SPECS["overtaking_10mps"], epoch_ns=0)
    lead_out = 10.0 * 12.0 - info["track_path_length_m"] - info["lead_in_m"]
    assert info["lead_in_m"] == pytest.approx(lead_out, abs=1e-9)
    assert info["lead_in_m"] > 0.0


def test_landing_impact_shape(references) -> None:
    ref = references["landing_impact"]
    f, w, t = ref.specific_force_head, ref.angular_velocity_head, ref.t_s
    td = SPECS["landing_impact"].params.touchdown_time_s
    before, after = t < td, t > td
    # Approach: steady, f_z slightly below g (5 deg nose up, 2 deg bank).
    assert np.ptp(f[before], axis=0).max() < 1e-9
    peak_i = int(np.argmax(f[:, 2]))
    assert 1.3 * G < f[peak_i, 2] < 1.7 * G
    assert td < t[peak_i] < td + 0.6
    rebound = f[peak_i:, 2].min()
    assert 0.6 * G < rebound < 0.95 * G  # below 1 g on the rebound
    # Roll rate peak from the second main gear, pitch rate peak from the nose gear.
    assert np.max(np.abs(w[after, 0])) > 0.05
    assert np.max(np.abs(w[after, 1])) > 0.04
    _, info = generate_reference(SPECS["landing_impact"], epoch_ns=0)
    assert (
        info["right_main_touchdown_s"] < info["left_main_touchdown_s"] < (info["nose_touchdown_s"])
    )
    # Highest frequency a few Hz (SPEC: about 2.6 Hz): airframe modes below 1 Hz, 99 % of
    # the signal energy below 4 Hz (the wheel spin-up jolts are the fastest part).
    assert max(modal_frequencies_hz(SPECS["landing_impact"].params)) < 2.6
    assert 1.0 < peaks(ref)["bandwidth_99pct_hz"] < 4.0
    # Spin-up: a longitudinal deceleration pulse right after each main gear touches.
    near_td = (t > td) & (t < td + 0.15)
    assert np.min(f[near_td, 0]) < f[0, 0] - 0.5


@pytest.mark.parametrize("name", ["overtaking_18mps", "landing_impact"])
def test_numerical_error_below_stated_covariance(name: str) -> None:
    """RK4 at 1 ms against 0.5 ms: far below the 1-sigma values written to the bags."""
    from dataclasses import replace

    spec = SPECS[name]
    if name == "landing_impact":  # the touchdown and rebound are in the first 3 s
        spec = replace(spec, params=replace(spec.params, duration_s=3.0))
    coarse, _ = generate_reference(spec, epoch_ns=0)
    fine, _ = generate_reference(spec, epoch_ns=0, fine_step_s=0.0005)
    df = np.abs(coarse.specific_force_head - fine.specific_force_head).max()
    dw = np.abs(coarse.angular_velocity_head - fine.angular_velocity_head).max()
    assert df < 0.1 * CONFIG.covariance.specific_force_std_mps2
    assert dw < 0.1 * CONFIG.covariance.angular_velocity_std_radps


def test_make_bags_cli(tmp_path: Path, capsys) -> None:
    assert main(["--check", "--only", "overtaking_10mps"]) == 0
    out = tmp_path / "b"
    assert main(["--out", str(out), "--only", "overtaking_18mps"]) == 0
    assert "peak_abs_f_y_mps2" in capsys.readouterr().out
    assert main(["--out", str(out), "--only", "overtaking_18mps"]) == 2
    assert "exists already, not overwriting" in capsys.readouterr().err
    assert main(["--out", str(out), "--only", "overtaking_18mps", "--force"]) == 0
    (out / "overtaking_18mps" / "notes.txt").write_text("mine")
    assert main(["--out", str(out), "--only", "overtaking_18mps", "--force"]) == 2
    assert "not removed" in capsys.readouterr().err
    assert main(["--out", str(out), "--only", "nope"]) == 2
