"""Tests of cascade_sim.aero.table: AeroTable interpolation, CSV/JSON files and their validation."""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path

import numpy as np
import pytest

from cascade_sim.aero.source import COEFFS, AeroSource, as_beta, as_k
from cascade_sim.aero.table import (
    FILE_COLUMNS,
    AeroInterpolationWarning,
    AeroTable,
    read_table,
)
from cascade_sim.aero.theodorsen import TheodorsenAero, theodorsen_k2l
from cascade_sim.errors import AeroError

# ----------------------------------------------------------------------------- helpers

TRIG_M = (-2, 0, 1, 3)  # harmonics e^{jmβ} of the synthetic source


class TrigSource(AeroSource):
    """Synthetic β-dependent source: Q(β, k) = Σ_m A_m(k) e^{jmβ}, A_m a cubic in k.

    Cubic in k, so the not-a-knot spline in k reproduces it exactly (to rounding);
    a trigonometric polynomial of degree 3 in β, so trigonometric interpolation on a
    uniform grid of N ≥ 8 points reproduces it exactly too.
    """

    elastic_axis = 0.1
    gust_reference = "midchord"

    def __init__(self, seed: int = 7):
        rng = np.random.default_rng(seed)
        shape = (len(TRIG_M), 4, 2, 3)  # (harmonic, power of k, row, col)
        self.a = rng.normal(size=shape) + 1j * rng.normal(size=shape)

    def k2l(self, beta, k):
        b, k = as_beta(beta), as_k(k)
        am = np.einsum("mpij,pk->mkij", self.a, np.stack([k**0, k, k**2, k**3]))
        return np.einsum("bm,mkij->bkij", np.exp(1j * np.outer(b, TRIG_M)), am)

    def d4_beta_bound(self, k: float) -> float:
        """max over β of |∂⁴Q/∂β⁴| ≤ Σ_m m⁴ max|A_m(k)|."""
        am = np.einsum("mpij,p->mij", self.a, [1.0, k, k**2, k**3])
        return float(sum(m**4 * np.abs(am[i]).max() for i, m in enumerate(TRIG_M)))

    def __repr__(self):
        return "TrigSource()"


def random_table(convention="ell", k=(0.1, 0.25, 0.5, 1.0, 2.0)):
    rng = np.random.default_rng(11)
    beta_deg = np.array([0.0, 22.5, 45.0, 180.0, 337.5])
    k = np.asarray(k)
    data = rng.normal(size=(5, k.size, 2, 3)) + 1j * rng.normal(size=(5, k.size, 2, 3))
    data = data * 10.0 ** rng.integers(-8, 8, size=data.shape)  # many orders of magnitude
    return AeroTable(beta_deg, k, data, elastic_axis=-0.35, gust_reference="leading_edge",
                     convention=convention, description="synthetic, many digits: 1/3 = 0.333…",
                     source="test", degrees=True)


def assert_same_table(a: AeroTable, b: AeroTable):
    assert np.array_equal(a.beta_deg, b.beta_deg)
    assert np.array_equal(a.k, b.k)
    assert np.array_equal(a.data, b.data)  # exact, bit for bit
    assert (a.elastic_axis, a.gust_reference, a.convention, a.description) == \
        (b.elastic_axis, b.gust_reference, b.convention, b.description)


# -------------------------------------------------------------------------- round trips

@pytest.mark.parametrize("suffix", [".csv", ".json"])
@pytest.mark.parametrize("convention, k", [("ell", (0.1, 0.25, 0.5, 1.0, 2.0)),
                                           ("k2l", (0.0, 0.25, 0.5, 1.0, 2.0))])
def test_file_round_trip_exact(tmp_path, suffix, convention, k):
    # Values are written with repr (shortest round-trip decimal), so reading gives back the
    # identical float64s; writing again gives the identical file.
    t = random_table(convention, k)
    p1, p2 = tmp_path / f"t1{suffix}", tmp_path / f"t2{suffix}"
    getattr(t, f"to_{suffix[1:]}")(p1)
    back = read_table(p1)
    assert_same_table(back, t)
    assert back.source == str(p1)
    getattr(back, f"to_{suffix[1:]}")(p2)
    assert p1.read_text(encoding="utf-8") == p2.read_text(encoding="utf-8")
    assert [f.name for f in tmp_path.iterdir() if f.name.startswith(".")] == []  # no temp files


def test_csv_json_cross_round_trip(tmp_path):
    t = random_table()
    t.to_csv(tmp_path / "a.csv")
    read_table(tmp_path / "a.csv").to_json(tmp_path / "a.json")
    read_table(tmp_path / "a.json").to_csv(tmp_path / "b.csv")
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()


def test_csv_layout(tmp_path):
    # The documented layout: metadata comments, the exact header, β outer / k inner.
    t = random_table()
    t.to_csv(tmp_path / "t.csv")
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert lines[:5] == ["# format = cascade_sim.aero_table", "# version = 1",
                         "# elastic_axis = -0.35", "# gust_reference = leading_edge",
                         "# convention = ell"]
    assert lines[6] == ",".join(FILE_COLUMNS)
    first = [float(v) for v in lines[7].split(",")]
    second = [float(v) for v in lines[8].split(",")]
    assert first[:2] == [0.0, 0.1] and second[:2] == [0.0, 0.25]
    assert first[2:4] == [t.data[0, 0, 0, 0].real, t.data[0, 0, 0, 0].imag]   # l_hh
    assert first[12:14] == [t.data[0, 0, 1, 2].real, t.data[0, 0, 1, 2].imag]  # l_aw


def test_write_is_atomic(tmp_path, monkeypatch):
    # A failure before the final os.replace leaves the old file intact and no temp file.
    t = random_table()
    p = tmp_path / "t.csv"
    p.write_text("old contents\n")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        t.to_csv(p)
    assert p.read_text() == "old contents\n"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["t.csv"]


# ------------------------------------------------------------------------ interpolation

def test_k_interpolation_of_theodorsen():
    # Reference: theodorsen_k2l (closed form) at the mid-points of the k grid.
    # Tolerance: a not-a-knot cubic spline has error ≤ C h⁴ max|d⁴Q/dk⁴|; in the end interval
    # it behaves like the cubic through the first 4 knots, whose error at the mid-point of the
    # first interval is |Q''''|/24 · (½·½·1½·2½) h⁴ ≈ 0.039 h⁴|Q''''| — we use 0.04 h⁴ max|Q''''|,
    # with max|Q''''| estimated by 4th differences on a fine grid (k²ℓ ~ k² ln k makes it
    # ~7e3 at k = 0.1).  The observed error is ~4e-4 (h = 0.049) and falls ~10× per halving
    # of h (asymptotically 16×; we require > 8×, i.e. order > 3).
    a = 0.3
    src = TheodorsenAero(a)
    kf = np.linspace(0.1, 2.0, 4001)
    q = theodorsen_k2l(kf, a)
    hf = kf[1] - kf[0]
    d4 = np.abs((q[4:] - 4 * q[3:-1] + 6 * q[2:-2] - 4 * q[1:-3] + q[:-4]) / hf**4).max()
    errs = []
    for n in (40, 79):
        k = np.linspace(0.1, 2.0, n)
        h = k[1] - k[0]
        t = AeroTable.from_source(src, [0.0], k)
        kq = 0.5 * (k[1:] + k[:-1])
        err = np.abs(t.k2l([0.0], kq)[0] - theodorsen_k2l(kq, a)).max()
        assert err <= 0.04 * h**4 * d4
        errs.append(err)
        # at the knots the table's own values come back (spline interpolates; rounding only)
        np.testing.assert_allclose(t.k2l([0.0], k)[0], theodorsen_k2l(k, a), rtol=1e-13,
                                   atol=1e-13)
        # ell() (inherited) = k2l / k²
        np.testing.assert_allclose(t.ell([0.0], kq)[0] * kq[:, None, None] ** 2,
                                   t.k2l([0.0], kq)[0], rtol=1e-14)
    assert errs[0] / errs[1] > 8.0


def test_k2l_table_down_to_zero():
    # A k2l-convention table may start at k = 0; the k²ℓ value there is a knot, so k = 0 is
    # served exactly (the quasi-steady limit) and small k are interpolated; ℓ would be ~1/k².
    src = TheodorsenAero(-0.2)
    k = np.linspace(0.0, 1.0, 21)
    t = AeroTable.from_source(src, [0.0], k)
    assert t.convention == "k2l" and t.k_range() == (0.0, 1.0)
    np.testing.assert_allclose(t.k2l([0.0], [0.0])[0], theodorsen_k2l([0.0], -0.2), rtol=1e-14)
    # Near k = 0 the spline is only first-order accurate: k²ℓ contains 2C(k) and
    # C(k) = 1 + O(k ln k), whose derivative is unbounded at 0; the linear-interpolation error
    # of k ln k on [0, h] is h/e, so with the factor 2 we allow h (observed 0.013, h = 0.05).
    h = k[1] - k[0]
    np.testing.assert_allclose(t.k2l([0.0], [h / 2])[0], theodorsen_k2l([h / 2], -0.2), rtol=0,
                               atol=h)
    with pytest.raises(AeroError, match="singular at k = 0"):
        t.ell([0.0], [0.0])


def test_beta_uniform_grid_trigonometric_interpolation_with_warning():
    # Reference: the synthetic TrigSource itself.  On a uniform grid of N = 8 β, FFT
    # interpolation is exact for harmonics |m| < 4 (here m = −2, 0, 1, 3) and the spline in k
    # is exact for cubics, so only rounding remains: 1e-12 relative to max|Q| (~30).
    src = TrigSource()
    k = np.linspace(0.2, 1.5, 6)
    t = AeroTable.from_source(src, 2 * np.pi * np.arange(8) / 8, k)
    bq = np.array([0.1, 1.0, 2.5, 4.0, 6.2])
    kq = np.array([0.2, 0.33, 0.9, 1.5])
    with pytest.warns(AeroInterpolationWarning) as rec:
        got = t.k2l(bq, kq)
    msg = str(rec[0].message)
    assert f"beta_deg = [{float(np.rad2deg(0.1))!r}, {float(np.rad2deg(1.0))!r}" in msg
    assert "not on the table's grid [0.0, 45.0, 90.0" in msg and "trigonometric" in msg
    ref = src.k2l(bq, kq)
    np.testing.assert_allclose(got, ref, atol=1e-12 * np.abs(ref).max())


def test_beta_nonuniform_grid_periodic_spline():
    # Reference: TrigSource.  On a non-uniform grid the periodic cubic spline's error is
    # ≤ (5/384) h_max⁴ max|∂⁴Q/∂β⁴| (observed ~0.003 h⁴|Q''''|, well inside), with
    # max|∂⁴Q/∂β⁴| ≤ Σ m⁴ |A_m(k)|.
    src = TrigSource()
    rng = np.random.default_rng(3)
    n = 32
    bg = np.sort(2 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n % (2 * np.pi))
    k = np.linspace(0.2, 1.5, 6)
    t = AeroTable.from_source(src, bg, k)
    bq = np.linspace(0.0, 2 * np.pi, 301)[:-1] + 1e-3
    with pytest.warns(AeroInterpolationWarning, match="periodic cubic spline"):
        got = t.k2l(bq, [0.77])
    h = np.diff(np.append(bg, bg[0] + 2 * np.pi)).max()
    err = np.abs(got - src.k2l(bq, [0.77])).max()
    assert err <= 5 / 384 * h**4 * src.d4_beta_bound(0.77)


def test_beta_on_grid_no_warning_and_modulo():
    # β on the grid (also given as β − 2π or β + 2π) returns the table's values, no warning.
    src = TrigSource()
    k = np.linspace(0.2, 1.5, 6)
    beta = 2 * np.pi * np.arange(8) / 8
    t = AeroTable.from_source(src, beta, k)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = t.k2l(np.concatenate([beta, beta[:3] - 2 * np.pi, beta[3:5] + 2 * np.pi]), k)
    np.testing.assert_allclose(got[:8], t.grid_k2l, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(got[8:11], t.grid_k2l[:3], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(got[11:], t.grid_k2l[3:5], rtol=1e-13, atol=1e-13)


def test_single_beta_table_is_constant_with_warning():
    t = AeroTable.from_source(TheodorsenAero(), [0.0], np.linspace(0.1, 1, 5))
    with pytest.warns(AeroInterpolationWarning, match="single-beta"):
        got = t.k2l([0.0, 1.0], [0.5])
    assert np.array_equal(got[0], got[1])


def test_k_out_of_range_raises_naming_k_and_range():
    t = AeroTable.from_source(TheodorsenAero(), [0.0], [0.1, 0.5, 1.0, 2.0])
    assert t.k_range() == (0.1, 2.0)
    with pytest.raises(AeroError, match=r"k = \[2\.5\] outside the table's range \[0\.1, 2\.0\]"):
        t.k2l([0.0], [1.0, 2.5])
    with pytest.raises(AeroError, match=r"k = \[0\.0, 0\.05\] outside .*\[0\.1, 2\.0\]"):
        t.k2l([0.0], [0.0, 0.05, 1.0])
    # the range ends themselves are inside (closed interval)
    assert t.k2l([0.0], [0.1, 2.0]).shape == (1, 2, 2, 3)


def test_at_elastic_axis_matches_theodorsen():
    # Reference: Theodorsen tabulated directly about the new axis/gust reference; the shift is
    # exact algebra on the grid (1e-13).
    k = np.linspace(0.1, 2.0, 8)
    t = AeroTable.from_source(TheodorsenAero(-0.4, "midchord"), [0.0, np.pi], k)
    moved = t.at_elastic_axis(0.25, "leading_edge")
    ref = AeroTable.from_source(TheodorsenAero(0.25, "leading_edge"), [0.0, np.pi], k)
    assert (moved.elastic_axis, moved.gust_reference) == (0.25, "leading_edge")
    np.testing.assert_allclose(moved.data, ref.data, rtol=1e-13, atol=1e-13 * np.abs(ref.data).max())


def test_constructor_validation():
    k = [0.1, 0.2, 0.3, 0.4]
    good = np.zeros((2, 4, 2, 3))
    with pytest.raises(AeroError, match=r"\[data\].*\(n_beta, n_k, 2, 3\) = \(2, 4, 2, 3\)"):
        AeroTable([0.0, 1.0], k, np.zeros((2, 4, 3, 2)), elastic_axis=0.0)
    bad = good.astype(complex)
    bad[1, 2, 1, 2] = complex(0, np.nan)
    with pytest.raises(AeroError, match=r"\[l_aw_im\].*k = 0\.3"):
        AeroTable([0.0, 1.0], k, bad, elastic_axis=0.0)
    with pytest.raises(AeroError, match=r"\[beta\].*outside \[0, 2π\)"):
        AeroTable([0.0, 7.0], k, good, elastic_axis=0.0)
    with pytest.raises(AeroError, match=r"\[elastic_axis\]"):
        AeroTable([0.0, 1.0], k, good, elastic_axis=float("inf"))
    with pytest.raises(AeroError, match=r"\[convention\]"):
        AeroTable([0.0, 1.0], k, good, elastic_axis=0.0, convention="cl")
    with pytest.raises(AeroError, match=r"\[k\].*at least 4"):
        AeroTable([0.0, 1.0], k[:3], good[:, :3], elastic_axis=0.0)


# ----------------------------------------------------------------- bad files: CSV table

def _good_csv_parts():
    """(metadata lines, header, rows) of a valid 3 β × 4 k ℓ-convention CSV table."""
    meta = ["# format = cascade_sim.aero_table", "# version = 1", "# elastic_axis = 0.2",
            "# gust_reference = midchord", "# convention = ell"]
    header = list(FILE_COLUMNS)
    rows = []
    for b in ("0.0", "120.0", "240.0"):
        for k in ("0.1", "0.2", "0.4", "0.8"):
            rows.append([b, k] + [f"{0.5 + i:.1f}" for i in range(12)])
    return meta, header, rows


def _render(meta, header, rows):
    return "\n".join(meta + [",".join(header)] + [",".join(r) for r in rows]) + "\n"


def _set(rows, i, col, value):
    rows[i][FILE_COLUMNS.index(col)] = value


def _m_nan(m, h, r): _set(r, 5, "l_ha_im", "nan")
def _m_inf(m, h, r): _set(r, 2, "l_aw_re", "-inf")
def _m_text(m, h, r): _set(r, 3, "l_hw_re", "1.0j")
def _m_missing_col(m, h, r):
    i = h.index("l_aw_im"); del h[i]; [row.pop(i) for row in r]
def _m_unknown_col(m, h, r): h.append("l_xx_re"); [row.append("0") for row in r]
def _m_dup_col(m, h, r): h[-1] = "l_aw_re"
def _m_fields(m, h, r): r[4].pop()
def _m_dup_point(m, h, r): r[5] = list(r[4])
def _m_unsorted_k(m, h, r): r[1], r[2] = r[2], r[1]
def _m_unsorted_beta(m, h, r): r[:] = r[4:8] + r[0:4] + r[8:]
def _m_nonrect_missing(m, h, r): del r[6]
def _m_nonrect_k(m, h, r): _set(r, 6, "k", "0.5")
def _m_k_zero(m, h, r): [_set(r, i, "k", "0.0") for i in (0, 4, 8)]
def _m_k_negative(m, h, r):
    m[4] = "# convention = k2l"; [_set(r, i, "k", "-0.1") for i in (0, 4, 8)]
def _m_beta_360(m, h, r): [_set(r, i, "beta_deg", "360.0") for i in range(8, 12)]
def _m_beta_negative(m, h, r): [_set(r, i, "beta_deg", "-120.0") for i in range(0, 4)]
def _m_beta_mod360(m, h, r):
    [_set(r, i, "beta_deg", "359.99999999999994") for i in range(8, 12)]
def _m_few_k(m, h, r): del r[11], r[7], r[3]
def _m_no_axis(m, h, r): del m[2]
def _m_axis_text(m, h, r): m[2] = "# elastic_axis = quarter"
def _m_unknown_meta(m, h, r): m.append("# reynolds = 1e6")
def _m_mach_text(m, h, r): m.append("# mach = transonic")
def _m_mach_negative(m, h, r): m.append("# mach = -0.5")
def _m_gap_alone(m, h, r): m.append("# gap_chord = 0.7")
def _m_gap_negative(m, h, r): m += ["# gap_chord = -0.7", "# stagger = 55"]
def _m_stagger_90(m, h, r): m += ["# gap_chord = 0.7", "# stagger = 90"]
def _m_bad_gust(m, h, r): m[3] = "# gust_reference = trailing_edge"
def _m_bad_conv(m, h, r): m[4] = "# convention = cl"
def _m_bad_version(m, h, r): m[1] = "# version = 2"
def _m_no_rows(m, h, r): r.clear()
def _m_free_comment(m, h, r): m.append("# computed with my CFD code")


BAD_CSV = [
    # (id, mutation, substrings the message must contain besides the file name)
    ("nan", _m_nan, ["[l_ha_im]", "'nan'", "not finite", "line 12"]),
    ("inf", _m_inf, ["[l_aw_re]", "'-inf'", "not finite"]),
    ("non-numeric", _m_text, ["[l_hw_re]", "'1.0j'", "not a number"]),
    ("missing column", _m_missing_col, ["[l_aw_im]", "missing column", "expected exactly"]),
    ("unknown column", _m_unknown_col, ["[l_xx_re]", "unknown column"]),
    ("duplicate column", _m_dup_col, ["[l_aw_re]", "column given twice"]),
    ("field count", _m_fields, ["line 11", "13 values", "expected 14"]),
    ("duplicate point", _m_dup_point, ["[beta_deg, k]", "duplicate grid point",
                                       "beta_deg = 120.0, k = 0.1", "lines 11 and 12"]),
    ("unsorted k", _m_unsorted_k, ["[k]", "sorted by beta_deg, then by k"]),
    ("unsorted beta", _m_unsorted_beta, ["[beta_deg]", "sorted by beta_deg"]),
    ("non-rectangular (missing point)", _m_nonrect_missing, ["[k]", "non-rectangular",
                                                             "has 3 k points"]),
    ("non-rectangular (other k)", _m_nonrect_k, ["[k]", "non-rectangular", "k = 0.5"]),
    ("k = 0", _m_k_zero, ["[k]", "'0.0'", "k > 0", "convention = k2l"]),
    ("k < 0", _m_k_negative, ["[k]", "'-0.1'", "k >= 0"]),
    ("beta 360", _m_beta_360, ["[beta_deg]", "'360.0'", "outside [0, 360)"]),
    ("beta < 0", _m_beta_negative, ["[beta_deg]", "'-120.0'", "outside [0, 360)"]),
    ("beta repeated mod 360", _m_beta_mod360, ["[beta_deg]", "modulo 360", "0.0",
                                               "359.99999999999994"]),
    ("fewer than 4 k", _m_few_k, ["[k]", "only 3 reduced frequencies", "at least 4"]),
    ("no elastic_axis", _m_no_axis, ["[elastic_axis]", "missing"]),
    ("bad elastic_axis", _m_axis_text, ["[elastic_axis]", "'quarter'", "not a number"]),
    ("unknown metadata", _m_unknown_meta, ["[reynolds]", "unknown metadata key"]),
    ("mach text", _m_mach_text, ["[mach]", "'transonic'", "not a number", "Mach number"]),
    ("mach < 0", _m_mach_negative, ["[mach]", "'-0.5'", ">= 0"]),
    ("gap_chord without stagger", _m_gap_alone, ["[stagger]", "missing", "give both or neither"]),
    ("gap_chord < 0", _m_gap_negative, ["[gap_chord]", "'-0.7'", "> 0"]),
    ("stagger 90", _m_stagger_90, ["[stagger]", "'90'", "|stagger| < 90"]),
    ("free comment", _m_free_comment, ["line 6", "not a '# key = value'"]),
    ("bad gust_reference", _m_bad_gust, ["[gust_reference]", "'trailing_edge'",
                                         "('midchord', 'leading_edge')"]),
    ("bad convention", _m_bad_conv, ["[convention]", "'cl'"]),
    ("bad version", _m_bad_version, ["[version]", "'2'", "not supported"]),
    ("no rows", _m_no_rows, ["no data rows"]),
]


@pytest.mark.parametrize("mutate, expected", [c[1:] for c in BAD_CSV], ids=[c[0] for c in BAD_CSV])
def test_bad_csv_messages(tmp_path, mutate, expected):
    meta, header, rows = _good_csv_parts()
    path = tmp_path / "cfd_table.csv"
    path.write_text(_render(meta, header, rows))
    read_table(path)  # the unmutated table is valid
    mutate(meta, header, rows)
    path.write_text(_render(meta, header, rows))
    with pytest.raises(AeroError) as exc:
        read_table(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: ")
    for s in expected:
        assert s in msg, f"{s!r} not in {msg!r}"


def test_csv_tolerates_spaces_and_column_order(tmp_path):
    # Columns in any order, spaces around names and values, blank lines: the same table.
    meta, header, rows = _good_csv_parts()
    order = list(reversed(range(len(header))))
    text = "\n".join(meta + [", ".join(header[i] for i in order), ""]
                     + [" , ".join(r[i] for i in order) for r in rows])
    (tmp_path / "a.csv").write_text(text)
    (tmp_path / "b.csv").write_text(_render(meta, header, rows))
    assert_same_table(read_table(tmp_path / "a.csv"), read_table(tmp_path / "b.csv"))


# ---------------------------------------------------------------- bad files: JSON table

def _good_json():
    return {"format": "cascade_sim.aero_table", "version": 1, "elastic_axis": 0.2,
            "gust_reference": "midchord", "beta_deg": [0.0, 180.0], "k": [0.1, 0.2, 0.4, 0.8],
            "coefficients": {c: {"re": [[1.0] * 4, [2.0] * 4], "im": [[0.5] * 4, [0.0] * 4]}
                             for c in COEFFS}}


def _j_del(key): return lambda o: o.pop(key)
def _j_set(key, value): return lambda o: o.__setitem__(key, value)
def _j_coef(name, part, value): return lambda o: o["coefficients"][name].__setitem__(part, value)


BAD_JSON = [
    ("missing k", _j_del("k"), ["[k]", "missing key"]),
    ("missing elastic_axis", _j_del("elastic_axis"), ["[elastic_axis]", "missing key"]),
    ("unknown key", _j_set("reynolds", 1e6), ["[reynolds]", "unknown key"]),
    ("mach text", _j_set("mach", "high"), ["[mach]", "'high'", "not a number"]),
    ("mach nan", _j_set("mach", float("nan")), ["[mach]", "nan", "finite number >= 0"]),
    ("format", _j_set("format", "other"), ["[format]", "'other'"]),
    ("version", _j_set("version", 2), ["[version]", "2", "not supported"]),
    ("elastic_axis text", _j_set("elastic_axis", "LE"), ["[elastic_axis]", "'LE'"]),
    ("unsorted k", _j_set("k", [0.1, 0.4, 0.2, 0.8]), ["[k]", "not sorted"]),
    ("k <= 0", _j_set("k", [0.0, 0.2, 0.4, 0.8]), ["[k]", "0.0", "k > 0"]),
    ("few k", _j_set("k", [0.1, 0.2, 0.4]), ["[k]", "at least 4"]),
    ("beta 360", _j_set("beta_deg", [0.0, 360.0]), ["[beta_deg]", "360.0", "outside [0, 360)"]),
    ("beta duplicate", _j_set("beta_deg", [0.0, 0.0]), ["[beta_deg]", "appears twice"]),
    ("nan", _j_coef("l_ah", "im", [[0.5, float("nan"), 0.5, 0.5], [0.0] * 4]),
     ["[coefficients.l_ah.im]", "nan", "not finite", "k = 0.2"]),
    ("shape", _j_coef("l_hw", "re", [[1.0] * 3, [2.0] * 3]),
     ["[coefficients.l_hw.re]", "(2, 3)", "(2, 4)"]),
    ("ragged", _j_coef("l_hw", "re", [[1.0] * 4, [2.0] * 3]), ["[coefficients.l_hw.re]"]),
    ("missing coefficient", lambda o: o["coefficients"].pop("l_aa"),
     ["[coefficients.l_aa]", "missing"]),
    ("unknown coefficient", lambda o: o["coefficients"].__setitem__("l_hq", {}),
     ["[coefficients.l_hq]", "unknown coefficient"]),
    ("missing part", lambda o: o["coefficients"]["l_hh"].pop("im"),
     ["[coefficients.l_hh]", "'re' and 'im'"]),
]


@pytest.mark.parametrize("mutate, expected", [c[1:] for c in BAD_JSON],
                         ids=[c[0] for c in BAD_JSON])
def test_bad_json_messages(tmp_path, mutate, expected):
    path = tmp_path / "cfd_table.json"
    obj = _good_json()
    path.write_text(json.dumps(obj))
    read_table(path)  # the unmutated table is valid
    mutate(obj)
    path.write_text(json.dumps(obj))  # (json writes NaN for float("nan"), as Python reads it)
    with pytest.raises(AeroError) as exc:
        read_table(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: ")
    for s in expected:
        assert s in msg, f"{s!r} not in {msg!r}"


def test_bad_file_types(tmp_path):
    p = tmp_path / "table.txt"
    p.write_text("x")
    with pytest.raises(AeroError, match=r"table\.txt: unknown table file type '\.txt'"):
        read_table(p)
    with pytest.raises(AeroError, match=r"nope\.csv: cannot read the table file"):
        read_table(tmp_path / "nope.csv")
    p = tmp_path / "broken.json"
    p.write_text('{"format": ')
    with pytest.raises(AeroError, match=r"broken\.json: invalid JSON at line 1"):
        read_table(p)


def test_docs_example_reads(tmp_path):
    # The example in docs_table_format.md is a valid table.
    doc = (Path(__file__).resolve().parents[1] / "docs_table_format.md").read_text()
    block = doc.split("```csv\n", 1)[1].split("```", 1)[0]
    (tmp_path / "example.csv").write_text(block)
    t = read_table(tmp_path / "example.csv")
    assert t.k.size >= 4 and t.elastic_axis == -0.2


@pytest.mark.parametrize("suffix", [".csv", ".json"])
def test_mach_metadata_round_trips_and_says_compressible(tmp_path, suffix):
    # The optional `mach` metadata (the relative Mach number the coefficients are for):
    # written only when stated, read back exactly, kept by the derived tables, and what
    # statespace_poles.is_compressible reads (fit --method auto then skips the real-root trial).
    from cascade_sim.statespace_poles import is_compressible

    t = random_table()
    assert t.mach is None and not is_compressible(t)
    t.to_csv(tmp_path / "plain.csv")
    assert "mach" not in (tmp_path / "plain.csv").read_text()     # unchanged files without it
    m = AeroTable(t.beta_deg, t.k, t.data, elastic_axis=t.elastic_axis, gust_reference=t.gust_reference,
                  convention=t.convention, description=t.description, degrees=True, mach=1.317)
    path = tmp_path / f"m{suffix}"
    getattr(m, f"to_{suffix[1:]}")(path)
    back = read_table(path)
    assert back.mach == 1.317 and is_compressible(back)
    assert back.at_elastic_axis(0.1).mach == 1.317
    assert_same_table(back, t)


@pytest.mark.parametrize("suffix", [".csv", ".json"])
def test_cascade_metadata_round_trips_and_gives_the_cut_ons(tmp_path, suffix):
    # The optional `gap_chord` and `stagger` metadata (with `mach`, the cascade the table is
    # for): written only when stated, read back exactly, kept by the derived tables, and
    # AeroTable.cut_ons from them.  Reference for the cut-ons: the identity that defines them,
    # the supersonic cut-off discriminant vanishing at k_c (cutoff_discriminant, the upstream
    # mode's axial-wavenumber quadratic), to rounding; and the subsonic operator's own
    # branch_points for a subsonic table (the same closed form, through the operator).
    from cascade_sim.aero.subsonic import SubsonicCascade
    from cascade_sim.aero.supersonic import cutoff_discriminant

    t = random_table()
    assert t.gap_chord is None and t.cut_ons([0.0], 2.0) is None
    t.to_csv(tmp_path / "plain.csv")
    assert "gap_chord" not in (tmp_path / "plain.csv").read_text()
    sc, xi, mach = 1 / 1.404, 55.0, 1.317
    m = AeroTable(t.beta_deg, t.k, t.data, elastic_axis=t.elastic_axis, gust_reference=t.gust_reference,
                  convention=t.convention, description=t.description, degrees=True, mach=mach,
                  gap_chord=sc, stagger=xi)
    path = tmp_path / f"m{suffix}"
    getattr(m, f"to_{suffix[1:]}")(path)
    back = read_table(path)
    assert (back.gap_chord, back.stagger) == (sc, xi)
    assert (back.at_elastic_axis(0.1).gap_chord, back.at_elastic_axis(0.1).stagger) == (sc, xi)
    assert_same_table(back, t)
    beta = 2 * np.pi * np.arange(14) / 14
    cuts = back.cut_ons(beta, 1.5)
    assert len(cuts) == 14 and sum(c.size for c in cuts) >= 14
    for b, c in zip(beta, cuts):
        for kc in c:
            d = [float(np.min(np.abs(cutoff_discriminant(b, kc * (1 + e), sc, xi, mach)))) for e in (0.0, 1e-3)]
            assert d[0] <= 1e-9 and d[1] >= 1e-5      # one mode's discriminant vanishes at k_c, not 1e-3 away
    sub = SubsonicCascade(gap_chord=1.0, stagger_deg=30.0, mach=0.5, elastic_axis=-0.2)
    st = AeroTable.from_source(sub, [0.0, np.pi], [0.1, 0.2, 0.4, 0.8])
    assert (st.gap_chord, st.stagger) == (1.0, 30.0)
    for a_, b_ in zip(st.cut_ons([0.0, np.pi], 3.0), sub.branch_points([0.0, np.pi], 3.0)):
        np.testing.assert_array_equal(a_, b_)


def test_from_source_carries_a_compressible_operators_mach():
    # A tabulated compressible operator says so; an incompressible one states nothing.
    from cascade_sim.aero.subsonic import SubsonicCascade

    sub = SubsonicCascade(gap_chord=1.0, stagger_deg=30.0, mach=0.5, elastic_axis=-0.2)
    assert AeroTable.from_source(sub, [0.0, np.pi], [0.1, 0.2, 0.4, 0.8]).mach == 0.5
    assert AeroTable.from_source(TheodorsenAero(), [0.0], [0.1, 0.2, 0.4, 0.8]).mach is None
