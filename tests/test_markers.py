"""Markers: positions on the disc, synthetic data, and the pose from measured markers
(the flight and marker files are tested in test_io.py)."""

import logging
import math

import jax
import numpy as np
import pytest

import frisbee_jax as fj
from frisbee_jax.frames import R_NC
from frisbee_jax.markers import (
    DEFAULT_MARKERS,
    MarkerData,
    check_markers,
    default_markers,
    marker_pose,
    marker_positions,
    synthesize,
)

# Shared with test_fit.py: the same synthesis settings reuse one compiled solve.
DURATION = 0.5


def _state(x=0.3, y=-0.2, z=1.1, phi=0.0, theta=0.0, gamma=0.0):
    return np.array([x, y, z, 8.0, 0.1, -1.0, phi, theta, gamma, -3.0, 0.5, -40.0])


def test_default_layout():
    m = default_markers()
    np.testing.assert_allclose(np.linalg.norm(m[:, :2], axis=1), 0.1, rtol=1e-15)
    np.testing.assert_array_equal(m[:, 2], 0.01)
    # 120° apart: consecutive in-plane directions have a dot product of cos 120°.
    u = m[:, :2] / 0.1
    np.testing.assert_allclose(np.sum(u * np.roll(u, -1, axis=0), axis=1), -0.5, atol=1e-15)
    np.testing.assert_array_equal(DEFAULT_MARKERS, m)


def test_flat_disc_markers_sit_at_offsets():
    y = _state()
    p = np.asarray(marker_positions(y, DEFAULT_MARKERS))
    # φ = θ = γ = 0: R_NC is the identity, so the positions are exactly r + m_i.
    np.testing.assert_allclose(p, y[:3] + DEFAULT_MARKERS, rtol=0, atol=1e-15)


def test_gamma_by_120_degrees_permutes_markers():
    y = _state(phi=0.2, theta=-0.3, gamma=0.7)
    y_turned = y.copy()
    y_turned[8] += 2 * math.pi / 3
    p = np.asarray(marker_positions(y, DEFAULT_MARKERS))
    q = np.asarray(marker_positions(y_turned, DEFAULT_MARKERS))
    # R3(γ + 120°) m_i = R3(γ) m_{i+1}: marker i moves to where marker i + 1 was.
    np.testing.assert_allclose(q, np.roll(p, -1, axis=0), atol=1e-14)
    assert np.min(np.linalg.norm(q - p, axis=1)) > 0.1  # γ really moves them


def test_positions_of_a_record_are_one_program_and_equal_to_each_states(caplog):
    # On concrete values one compiled program (eager, the vmapped rotation compiled
    # one program per operation: design/decisions.md D39); the same positions as
    # state by state, and inside a trace.
    ys = np.stack([_state(phi=0.1 * k, theta=-0.05 * k, gamma=0.3 * k) for k in range(7)])
    with caplog.at_level(logging.WARNING), jax.log_compiles():
        p = np.asarray(marker_positions(ys, DEFAULT_MARKERS))
    compiled = [r.getMessage() for r in caplog.records if r.getMessage().startswith("Compiling")]
    assert len(compiled) <= 1, compiled
    each = [np.asarray(marker_positions(y, DEFAULT_MARKERS)) for y in ys]
    np.testing.assert_allclose(p, np.stack(each), rtol=0, atol=1e-15)
    traced = jax.jit(lambda y: marker_positions(y, DEFAULT_MARKERS))(ys)
    np.testing.assert_allclose(traced, p, rtol=0, atol=1e-15)


def test_centroid_is_on_the_disc_axis():
    phi, theta, h = 0.25, -0.4, 0.01
    ys = np.stack([_state(phi=phi, theta=theta, gamma=g) for g in (0.0, 1.0, 2.5)])
    p = np.asarray(marker_positions(ys, DEFAULT_MARKERS))
    assert p.shape == (3, 3, 3)
    # b3 = R_NC e3 = (sin θ, −sin φ cos θ, cos φ cos θ) (design/conventions.md), for any γ.
    b3 = np.array(
        [math.sin(theta), -math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta)]
    )
    np.testing.assert_allclose(p.mean(axis=1), ys[:, :3] + h * b3, atol=1e-15)
    # A rigid motion keeps the distances between markers: side 0.1 √3.
    sides = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)
    np.testing.assert_allclose(sides, 0.1 * math.sqrt(3), rtol=1e-14)


@pytest.fixture(scope="module")
def flights():
    f = fj.paper_flight("bffl8")
    clean = synthesize(
        f.state0, f.reconstructed, markers=DEFAULT_MARKERS, duration=DURATION, noise=0.0
    )
    noisy = synthesize(
        f.state0, f.reconstructed, markers=DEFAULT_MARKERS, duration=DURATION, noise=0.001, seed=3
    )
    return clean, noisy


def test_synthesize_layout_and_noise(flights):
    clean, noisy = flights
    n_t = math.floor(DURATION * 120) + 1
    assert len(clean) == 3 * n_t
    np.testing.assert_allclose(np.unique(clean.times), np.arange(n_t) / 120, atol=1e-15)
    np.testing.assert_array_equal(clean.marker, np.tile([0, 1, 2], n_t))
    # The first sample is the release state's markers.
    f = fj.paper_flight("bffl8")
    first = np.asarray(marker_positions(f.state0.to_array(), DEFAULT_MARKERS))
    np.testing.assert_allclose(clean.xyz[:3], first, atol=1e-15)
    # The noise: 549 draws, so the sample σ is within 15 % of 1 mm (its relative
    # standard deviation is 1/sqrt(2·549) = 3 %) and the mean is ~0 (σ/√549 = 4e-5 m).
    e = noisy.xyz - clean.xyz
    assert abs(np.std(e) / 0.001 - 1) < 0.15
    assert abs(np.mean(e)) < 2e-4


def test_marker_data_checks():
    with pytest.raises(ValueError, match=r"xyz must have shape \(n, 3\)"):
        MarkerData([0.0], [0], [[1.0, 2.0]])
    with pytest.raises(ValueError, match="one entry per row"):
        MarkerData([0.0, 1.0], [0], [[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError, match="markers must have shape"):
        check_markers([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="must be finite"):
        check_markers([[0.0, 0.0, math.nan]])


def test_marker_pose_recovers_a_rigid_motion():
    # Markers placed by marker_positions at a known state: the Kabsch fit gives back
    # the centre of mass and R_NC to round-off (1e-12: SVD of a 3 x 3 matrix in float64).
    y = _state(phi=0.3, theta=-0.4, gamma=2.0)
    measured = np.asarray(marker_positions(y, DEFAULT_MARKERS))
    r, R = marker_pose(DEFAULT_MARKERS, measured)
    np.testing.assert_allclose(r, y[:3], atol=1e-12)
    np.testing.assert_allclose(R, np.asarray(R_NC(y[6], y[7], y[8])), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)  # a rotation, not a reflection


def test_synthesize_refuses_a_record_cut_short_by_the_solver():
    # A step budget far too small: the solve stops early, which must not be passed
    # off as a shorter record.
    f = fj.paper_flight("bffl8")
    with pytest.raises(ValueError, match="could not be simulated to the end of the record: max"):
        synthesize(f.state0, f.reconstructed, duration=DURATION, noise=0.0, max_steps=4)


def test_sampling_lines_of_synthetic_data():
    """MarkerData.sampling_lines: the samples kept, and a note when later times were
    left out (landed with the ground on, or a solve that stopped)."""
    from frisbee_jax.markers import MarkerData

    data = MarkerData(np.repeat([0.0, 0.5], 3), np.tile([0, 1, 2], 2), np.zeros((6, 3)))
    assert data.sampling_lines(3, 2, 2.0, 0.001, 7, True) == [
        "samples      2 times at 2 Hz x 3 markers = 6 rows; noise 0.001 m (seed 7)"
    ]
    lines = data.sampling_lines(3, 5, 2.0, 0.0, 0, True)
    assert lines[1] == "note         landed: 3 later times left out (last 0.5 s)"
    empty = MarkerData(np.zeros(0), np.zeros(0), np.zeros((0, 3)))
    assert empty.sampling_lines(3, 4, 1.0, 0.0, 0, False)[1] == (
        "note         the solve stopped: 4 later times left out (last nan s)"
    )
