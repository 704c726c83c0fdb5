"""Property-based tests (hypothesis) of the readers in rotor_id.io.

The example-based tests in test_io_{rotor_toml,modes_csv,shapes_csv}.py pin
each documented rule once; these tests draw many random valid files and
random corruptions of them:

1. valid rotor TOML (1-6 segments, optional core, rings, discs) reads back
   equal to the Rotor built directly, without warnings, whether written by an
   independent serializer here or by ``dumps_rotor``;
2. one random corruption of a valid rotor file always raises InputError (never
   another exception type) naming the file and, for a key corruption, the
   dotted key; a UTF-8 BOM is tolerated;
3. valid modes CSVs round-trip their numbers exactly; corruptions raise
   InputError naming the row (or ``row 1`` for the header); ``-`` is skipped
   with a note;
4. shapes CSVs: random valid files load; a position off the shaft names its row;
5. a ~10 MB modes CSV loads in seconds.

Settings are derandomized with no example database, so CI runs the same
examples every time and nothing is written into the tree.
"""

from __future__ import annotations

import csv
import io
import math
import time
import warnings
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rotor_id.errors import ImplausibleValueWarning, InputError
from rotor_id.geometry import Core, Disc, Material, Ring, Rotor, ShaftSegment
from rotor_id.io import dumps_rotor, load_modes, load_rotor, load_shapes, loads_rotor

PROPS = settings(
    max_examples=80,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
FEW = settings(PROPS, max_examples=50)

BOM = "\ufeff"


# ============================================================ rotor strategies
def _floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(min_value=lo, max_value=hi, allow_nan=False, allow_infinity=False)


_fraction = _floats(0.0, 1.0)

_names = st.text(min_size=1, max_size=16).filter(lambda s: s.strip())


def _od_over(segments: list[dict[str, Any]], start: float, end: float) -> float:
    """The largest outer diameter of the segments over ``start`` .. ``end`` (clipped to the shaft)."""
    x0, ods = 0.0, []
    for seg in segments:
        x1 = x0 + seg["length_m"]
        if x0 < end and x1 > max(start, 0.0):
            ods.append(seg["outer_diameter_m"])
        x0 = x1
    return max(ods) if ods else 0.0


@st.composite
def rotor_dicts(draw, with_ring: bool = False) -> dict[str, Any]:
    """A TOML-shaped dict of a valid, plausible rotor (SI units, floats only); ``with_ring``: a core and a ring."""
    data: dict[str, Any] = {"name": draw(_names)}
    if draw(st.booleans()):
        data["note"] = draw(st.text(max_size=40))
    material = {
        "youngs_modulus_pa": draw(_floats(5e10, 5e11)),
        "poisson_ratio": draw(_floats(0.05, 0.45)),
        "density_kg_m3": draw(_floats(2000.0, 20000.0)),
    }
    segments = []
    for _ in range(draw(st.integers(1, 6))):
        seg = {"length_m": draw(_floats(0.02, 1.0)), "outer_diameter_m": draw(_floats(0.01, 0.3))}
        if draw(st.booleans()):
            seg["inner_diameter_m"] = seg["outer_diameter_m"] * draw(_floats(0.0, 0.9))
        segments.append(seg)
    data["shaft"] = {"material": material, "segments": segments}
    length = sum(s["length_m"] for s in segments)

    core = None
    if with_ring or draw(st.booleans()):
        start = length * draw(_floats(0.0, 0.9))
        # b <= 0.95: the core ends strictly inside the shaft, leaving room for a right ring
        core_length = (length - start) * draw(_floats(0.05, 0.95))
        # the given bore, on the shaft under the core (formats.md section 1: no more than an interference fit)
        bore = _od_over(segments, start, start + core_length) * draw(_floats(1.0, 1.5))
        outer = bore * draw(_floats(1.1, 3.0))
        # a mass some metal gives for the annulus, no heavier than solid steel (warnings otherwise)
        mass = math.pi / 4 * (outer**2 - bore**2) * core_length * draw(_floats(1600.0, 7800.0))
        core = {"start_m": start, "length_m": core_length, "outer_diameter_m": outer, "inner_diameter_m": bore,
                "mass_kg": mass}
        if draw(st.booleans()):
            core["yoke_diameter_m"] = bore + (outer - bore) * draw(_floats(0.1, 1.0))
        data["core"] = core

    if core is not None:
        rings = []
        end = core["start_m"] + core["length_m"]
        for _ in range(draw(st.integers(1 if with_ring else 0, 2))):
            side = draw(st.sampled_from(["left", "right"]))
            room = core["start_m"] if side == "left" else length - end
            # t <= 0.99: Rotor checks the ring's CG against the shaft end without tolerance
            ring = {"side": side, "length_m": draw(_floats(0.001, 0.1)), "cg_offset_m": room * draw(_floats(0.0, 0.99))}
            span = ((core["start_m"] - ring["length_m"], core["start_m"]) if side == "left"
                    else (end, end + ring["length_m"]))
            shaft_od = _od_over(segments, *span)  # the ring's bore is not below the shaft's
            inner = core.get("yoke_diameter_m", core["inner_diameter_m"])
            if draw(st.booleans()) or inner < shaft_od:
                inner = shaft_od * draw(_floats(1.0, 1.2))
                ring["inner_diameter_m"] = inner
            ring["outer_diameter_m"] = inner * draw(_floats(1.05, 2.0)) + 1e-3
            volume = math.pi / 4 * (ring["outer_diameter_m"] ** 2 - inner**2) * ring["length_m"]
            ring["mass_kg"] = volume * draw(_floats(1600.0, 21000.0))
            rings.append(ring)
        if rings:
            data["rings"] = rings

    discs = []
    for _ in range(draw(st.integers(0, 2))):
        disc = {"position_m": length * draw(_fraction), "mass_kg": draw(_floats(0.01, 100.0))}
        if draw(st.booleans()):
            disc["diametral_inertia_kg_m2"] = draw(_floats(0.0, 1.0))
        if draw(st.booleans()):
            disc["polar_inertia_kg_m2"] = draw(_floats(0.0, 1.0))
        discs.append(disc)
    if discs:
        data["discs"] = discs
    return data


def rotor_from_dict(data: dict[str, Any]) -> Rotor:
    """The Rotor built directly (not through any reader) from a dict of :func:`rotor_dicts`."""
    shaft = data["shaft"]
    return Rotor(
        name=data["name"],
        note=data.get("note", ""),
        material=Material(**shaft["material"]),
        segments=tuple(ShaftSegment(**s) for s in shaft["segments"]),
        core=Core(**data["core"]) if "core" in data else None,
        rings=tuple(Ring(**r) for r in data.get("rings", ())),
        discs=tuple(Disc(**d) for d in data.get("discs", ())),
    )


# ------------------------------------------- an independent, minimal TOML writer
def _toml_str(text: str) -> str:
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return _toml_str(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(value)


def _is_table_array(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def to_toml(data: dict[str, Any], prefix: str = "") -> str:
    """TOML text for a nested dict: scalars first, then [tables] and [[arrays of tables]]."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict) and not _is_table_array(v)]
    out = "\n".join(lines) + ("\n" if lines else "")
    for key, value in data.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            scalars = [v for v in value.values() if not isinstance(v, dict) and not _is_table_array(v)]
            out += (f"\n[{name}]\n" if scalars or not value else "") + to_toml(value, name)
        elif _is_table_array(value):
            for item in value:
                out += f"\n[[{name}]]\n" + to_toml(item, name)
    return out


def _no_warnings_load(path) -> Rotor:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rotor = load_rotor(path)
    implausible = [w for w in caught if issubclass(w.category, ImplausibleValueWarning)]
    assert not implausible, [str(w.message) for w in implausible]
    return rotor


# ================================================= 1. valid rotor files round-trip
@PROPS
@given(data=rotor_dicts())
def test_valid_rotor_file_reads_back_equal_without_warnings(tmp_path, data):
    expected = rotor_from_dict(data)
    path = tmp_path / "rotor.toml"
    path.write_text(to_toml(data), encoding="utf-8")
    assert _no_warnings_load(path) == expected
    # and through the package's own writer
    path.write_text(dumps_rotor(expected), encoding="utf-8")
    loaded = _no_warnings_load(path)
    assert loaded == expected
    assert loaded.source == str(path)
    assert dumps_rotor(loaded) == dumps_rotor(expected)


# ================================================= 2. corrupted rotor files
def _leaves(data: dict[str, Any], prefix: str = ""):
    """(parent, key, dotted name) of every scalar leaf of a rotor dict."""
    for key, value in data.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            yield from _leaves(value, name)
        elif _is_table_array(value):
            for i, item in enumerate(value):
                yield from _leaves(item, f"{name}.{i + 1}")  # tables counted from 1, as [uncertainty] paths
        else:
            yield data, key, name


def _tables(data: dict[str, Any], prefix: str = ""):
    """(table, dotted name) of every table of a rotor dict, the top level included."""
    yield data, prefix
    for key, value in data.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            yield from _tables(value, name)
        elif _is_table_array(value):
            for i, item in enumerate(value):
                yield from _tables(item, f"{name}.{i + 1}")


_OPTIONAL_KEYS = {"note", "inner_diameter_m", "yoke_diameter_m", "diametral_inertia_kg_m2", "polar_inertia_kg_m2",
                  "core", "rings", "discs"}
_ALLOWED = {"name", "note", "shaft", "core", "rings", "discs", "material", "segments", "youngs_modulus_pa",
            "poisson_ratio", "density_kg_m3", "length_m", "outer_diameter_m", "inner_diameter_m", "start_m",
            "yoke_diameter_m", "mass_kg", "side", "cg_offset_m", "position_m", "diametral_inertia_kg_m2",
            "polar_inertia_kg_m2"}


def _numeric_leaves(data):
    return [(t, k, n) for t, k, n in _leaves(data) if isinstance(t[k], float)]


ROTOR_CORRUPTIONS = ["delete", "wrong_type", "nan", "inf", "length", "inner_outer", "stray", "empty", "bom",
                     "core_off", "ring_side", "huge_integer", "deep_nesting"]


@st.composite
def corrupted_rotor_files(draw, kind: str):
    """(text, dotted key the error must name or None, whether a clean load is also acceptable)."""
    data = draw(rotor_dicts(with_ring=kind in ("core_off", "ring_side") or draw(st.booleans())))

    if kind == "empty":
        return draw(st.sampled_from(["", "\n", "   \n\t\n", "# only a comment\n", BOM])), None, False
    if kind == "bom":
        return BOM + to_toml(data), None, True

    if kind == "delete":
        # a required key: a leaf, or a whole required table ("shaft", "shaft.material", "shaft.segments")
        choices = [(t, k, n) for t, k, n in _leaves(data) if k not in _OPTIONAL_KEYS]
        choices += [(data, "shaft", "shaft"), (data["shaft"], "material", "shaft.material"),
                    (data["shaft"], "segments", "shaft.segments")]
        table, key, field = draw(st.sampled_from(choices))
        del table[key]
    elif kind == "wrong_type":
        table, key, field = draw(st.sampled_from(_numeric_leaves(data)))
        table[key] = draw(st.one_of(st.text(max_size=8), st.booleans(),
                                    st.lists(_floats(-1.0, 1.0), max_size=3), st.integers(-3, 3).map(str)))
    elif kind in ("nan", "inf"):
        table, key, field = draw(st.sampled_from(_numeric_leaves(data)))
        table[key] = math.nan if kind == "nan" else draw(st.sampled_from([math.inf, -math.inf]))
    elif kind == "huge_integer":  # an integer no float holds (OverflowError), or beyond int()'s digit limit
        table, key, field = draw(st.sampled_from(_numeric_leaves(data)))
        digits = draw(st.sampled_from([310, 400, 1000, 5000]))
        table[key] = "HUGE"
        text = to_toml(data).replace(f'{key} = "HUGE"', f"{key} = {draw(st.integers(1, 9))}" + "0" * (digits - 1))
        return text, (field if digits < 4300 else None), False
    elif kind == "deep_nesting":  # a stray key whose value nests too deeply for the parser's recursion
        depth = draw(st.sampled_from([2000, 5000]))
        opener, closer = draw(st.sampled_from([("[", "]"), ("{a = ", "}")]))
        return f"deep = {opener * depth}1{closer * depth}\n" + to_toml(data), None, False
    elif kind == "length":
        choices = [(t, k, n) for t, k, n in _leaves(data) if k == "length_m"]
        table, key, field = draw(st.sampled_from(choices))
        table[key] = draw(st.sampled_from([0.0, -0.0])) if draw(st.booleans()) else -draw(_floats(1e-9, 10.0))
    elif kind == "inner_outer":
        choices = [t for t, _ in _tables(data) if "outer_diameter_m" in t]
        table = draw(st.sampled_from(choices))
        # the dotted name of that table
        field = next(n for t, n in _tables(data) if t is table) + ".inner_diameter_m"
        table["inner_diameter_m"] = table["outer_diameter_m"] * draw(_floats(1.0, 3.0))
        if "yoke_diameter_m" in table:  # the yoke check would otherwise name the yoke first: drop it
            del table["yoke_diameter_m"]
    elif kind == "core_off":
        core = data["core"]
        length = sum(s["length_m"] for s in data["shaft"]["segments"])
        if draw(st.booleans()):
            core["start_m"] = length - core["length_m"] * draw(_floats(0.01, 0.99))  # sticks out at the right
            field = "core.length_m"
        else:
            core["start_m"] = -draw(_floats(1e-6, 1.0))  # starts left of the shaft
            field = "core.start_m"
    elif kind == "ring_side":
        i = draw(st.integers(0, len(data["rings"]) - 1))
        data["rings"][i]["side"] = draw(st.sampled_from(["middle", "Left", "", "both", "right "]))
        field = f"rings.{i + 1}.side"
    elif kind == "stray":
        table, name = draw(st.sampled_from(list(_tables(data))))
        key = draw(st.from_regex(r"[a-z][a-z_]{0,12}", fullmatch=True).filter(lambda k: k not in _ALLOWED))
        table[key] = draw(st.one_of(_floats(0.0, 1.0), st.text(max_size=5), st.booleans()))
        field = f"{name}.{key}" if name else key
    else:  # pragma: no cover
        raise AssertionError(kind)
    return to_toml(data), field, False


@pytest.mark.parametrize("kind", ROTOR_CORRUPTIONS)
@settings(PROPS, max_examples=25)
@given(data=st.data())
def test_corrupted_rotor_file_raises_input_error_naming_file_and_key(tmp_path, kind, data):
    text, field, may_load = data.draw(corrupted_rotor_files(kind))
    path = tmp_path / "corrupt.toml"
    path.write_text(text, encoding="utf-8")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ImplausibleValueWarning)
            rotor = load_rotor(path)
    except InputError as err:  # any other exception type fails the test
        assert err.file == str(path)
        assert str(path) in str(err)
        if field is not None:
            assert err.field == field, (err.field, field, str(err))
            assert field in str(err)
    else:
        assert may_load, f"loaded a corrupted file without error:\n{text}"
        assert rotor == loads_rotor(text.lstrip(BOM))


@FEW
@given(data=rotor_dicts(), cut=_fraction)
def test_truncated_rotor_file_loads_or_raises_input_error(tmp_path, data, cut):
    """A file cut anywhere (a half-written copy) is never a bare traceback."""
    text = to_toml(data)
    text = text[: int(len(text) * cut)]
    path = tmp_path / "cut.toml"
    path.write_text(text, encoding="utf-8")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ImplausibleValueWarning)
            load_rotor(path)
    except InputError as err:
        assert str(path) in str(err)


# ================================================= 3. modes CSV
_rotor_names = st.from_regex(r"[A-Za-z][A-Za-z0-9_]{0,7}", fullmatch=True)
_frequencies = _floats(1e-3, 1e6).filter(lambda f: f > 0)
_stds = st.one_of(st.none(), _floats(1e-6, 1e3).filter(lambda s: s > 0))


@st.composite
def modes_tables(draw):
    """{rotor: {mode: (frequency or None for '-', std or None)}}: a valid modes file's content."""
    names = draw(st.lists(_rotor_names, min_size=1, max_size=4, unique=True))
    table = {}
    for name in names:
        labels = draw(st.lists(st.integers(1, 60), min_size=1, max_size=12, unique=True))
        table[name] = {m: (draw(st.one_of(_frequencies, st.just(None))) if draw(_fraction) < 0.15
                           else draw(_frequencies), draw(_stds)) for m in labels}
    return table


def _modes_rows(table) -> list[list[str]]:
    rows = []
    for name, modes in table.items():
        for mode, (freq, std) in modes.items():
            rows.append([name, str(mode), "-" if freq is None else repr(freq), "" if std is None else repr(std)])
    return rows


def _csv_text(header: list[str], rows: list[list[str]]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()


MODES_HEADER = ["rotor", "mode", "frequency_hz", "std_hz"]


@PROPS
@given(table=modes_tables(), order=st.randoms(use_true_random=False), bom=st.booleans(), pad=st.booleans())
def test_valid_modes_csv_round_trips_the_numbers(tmp_path, table, order, bom, pad):
    rows = _modes_rows(table)
    order.shuffle(rows)
    if pad:
        rows = [[f" {c}  " for c in row] for row in rows]
    path = tmp_path / "modes.csv"
    path.write_text((BOM if bom else "") + _csv_text(MODES_HEADER, rows), encoding="utf-8")
    got = load_modes(path)
    assert list(got) == list(dict.fromkeys(row[0].strip() for row in rows))
    for name, modes in table.items():
        m = got[name]
        measured = sorted(k for k, (f, _) in modes.items() if f is not None)
        assert m.rotor == name and m.source == str(path)
        assert m.labels == tuple(measured)
        assert m.frequencies_hz.tolist() == [modes[k][0] for k in measured]
        expected_std = [math.nan if modes[k][1] is None else modes[k][1] for k in measured]
        assert np.array_equal(m.std_hz, np.array(expected_std), equal_nan=True)
        skipped = sorted(k for k, (f, _) in modes.items() if f is None)
        assert len(m.notes) == len(skipped)
        for k in skipped:  # the documented skip: a note naming the row, not a zero
            line = 2 + next(i for i, r in enumerate(rows) if r[0].strip() == name and r[1].strip() == str(k))
            assert any(note.startswith(f"row {line}: mode {k} ") for note in m.notes), m.notes


@PROPS
@given(table=modes_tables())
def test_modes_csv_without_rotor_column_round_trips_with_rotor_given(tmp_path, table):
    name, modes = next(iter(table.items()))
    rows = [r[1:] for r in _modes_rows({name: modes})]
    path = tmp_path / "modes.csv"
    path.write_text(_csv_text(MODES_HEADER[1:], rows), encoding="utf-8")
    m = load_modes(path, rotor="given")["given"]
    measured = sorted(k for k, (f, _) in modes.items() if f is not None)
    assert m.labels == tuple(measured)
    assert m.frequencies_hz.tolist() == [modes[k][0] for k in measured]


_BAD_FREQUENCIES = st.one_of(
    st.sampled_from(["0", "0.0", "-0", "nan", "NaN", "inf", "-inf", "1e999", "abc", "12 Hz", "1,2", "true", "--"]),
    _floats(1e-6, 1e6).map(lambda f: repr(-f)),
)


MODES_CORRUPTIONS = ["frequency", "std", "mode", "duplicate", "stray", "empty", "dash", "cells"]


@st.composite
def corrupted_modes_files(draw, kind: str):
    """(text, expected field, fragment of the message, or None when the file must load with a skip)."""
    rows = _modes_rows(draw(modes_tables()))
    rows = [[r[0], r[1], r[2] if r[2] != "-" else "1.0", r[3]] for r in rows]  # start from fully measured
    header = list(MODES_HEADER)
    i = draw(st.integers(0, len(rows) - 1))
    field, fragment = f"row {i + 2}", None
    if kind == "frequency":
        rows[i][2] = draw(_BAD_FREQUENCIES)
        fragment = "frequency_hz"
    elif kind == "std":
        rows[i][3] = draw(st.sampled_from(["0", "-1.5", "nan", "inf", "x", "-0.0"]))
        fragment = "std_hz"
    elif kind == "mode":
        rows[i][1] = draw(st.sampled_from(["0", "-1", "1.5", "one", "1e3", " ", "+1", "9" * 5000]))
        fragment = "mode"
    elif kind == "duplicate":
        dup = list(rows[i])
        dup[2] = repr(draw(_frequencies))
        rows.append(dup)
        field, fragment = f"row {len(rows) + 1}", f"row {i + 2}"
    elif kind == "stray":
        at = draw(st.integers(0, len(header)))
        stray = draw(st.sampled_from(["notes", "freq_hz", "", "Rotor", "std"]))
        header.insert(at, stray)
        for r in rows:
            r.insert(at, "x")
        field, fragment = "row 1", "unknown column"
    elif kind == "cells":
        rows[i] = rows[i] + ["extra"] if draw(st.booleans()) else rows[i][:-1]
        fragment = "cells"
    elif kind == "empty":
        return draw(st.sampled_from(["", "\n\n", "  \n", BOM])), None, "empty"
    elif kind == "dash":
        rows[i][2] = "-"
        return _csv_text(header, rows), (rows[i][0], int(rows[i][1]), i + 2), None
    return _csv_text(header, rows), field, fragment


@pytest.mark.parametrize("kind", MODES_CORRUPTIONS)
@settings(PROPS, max_examples=25)
@given(data=st.data())
def test_corrupted_modes_csv_raises_input_error_naming_the_row(tmp_path, kind, data):
    text, field, fragment = data.draw(corrupted_modes_files(kind))
    path = tmp_path / "modes.csv"
    path.write_text(text, encoding="utf-8")
    if fragment is None:  # the '-' cell: skipped with a note naming the row, never an error
        name, mode, line = field
        m = load_modes(path)[name]
        assert mode not in m.labels
        assert any(note.startswith(f"row {line}: mode {mode} ") for note in m.notes), m.notes
        return
    with pytest.raises(InputError) as info:
        load_modes(path)
    err = info.value
    assert err.file == str(path) and str(path) in str(err)
    assert err.field == field, (err.field, field, str(err))
    if field is not None:
        assert field in str(err)
    assert fragment in str(err), str(err)


# ================================================= 4. shapes CSV
@st.composite
def shapes_cases(draw):
    """(rotor, rows [mode, position, amplitude]) of a valid shapes file on that rotor's shaft."""
    rotor = rotor_from_dict(draw(rotor_dicts()))
    length = rotor.shaft_length_m
    rows = []
    for mode in draw(st.lists(st.integers(1, 8), min_size=1, max_size=4, unique=True)):
        positions = draw(st.lists(_fraction.map(lambda t: length * t), min_size=1, max_size=8, unique=True))
        amplitudes = [draw(_floats(-10.0, 10.0)) for _ in positions]
        if all(a == 0.0 for a in amplitudes):
            amplitudes[0] = 1.0
        rows += [[str(mode), repr(x), repr(a)] for x, a in zip(positions, amplitudes)]
    return rotor, rows


@PROPS
@given(case=shapes_cases(), order=st.randoms(use_true_random=False))
def test_valid_shapes_csv_loads_sorted_on_the_shaft(tmp_path, case, order):
    rotor, rows = case
    order.shuffle(rows)
    path = tmp_path / "shapes.csv"
    path.write_text(_csv_text(["mode", "position_m", "amplitude"], rows), encoding="utf-8")  # the one geometry names it
    shapes = load_shapes(path, rotors=rotor)[rotor.name]
    expected: dict[int, list[tuple[float, float]]] = {}
    for mode, x, a in rows:
        expected.setdefault(int(mode), []).append((float(x), float(a)))
    assert shapes.labels == tuple(sorted(expected))
    for mode, points in expected.items():
        x, a = shapes.for_mode(mode)
        points.sort()
        assert x.tolist() == [p[0] for p in points]
        assert a.tolist() == [p[1] for p in points]
        assert np.all(x >= 0) and np.all(x <= rotor.shaft_length_m)


@PROPS
@given(case=shapes_cases(), pick=_fraction, beyond=st.booleans(), by=_floats(1e-6, 10.0))
def test_shape_position_off_the_shaft_names_the_row(tmp_path, case, pick, beyond, by):
    rotor, rows = case
    i = min(int(pick * len(rows)), len(rows) - 1)
    length = rotor.shaft_length_m
    rows[i][1] = repr(length * (1.0 + 1e-6) + by) if beyond else repr(-by)
    path = tmp_path / "shapes.csv"
    path.write_text(_csv_text(["mode", "position_m", "amplitude"], rows), encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_shapes(path, rotors=rotor)
    err = info.value
    assert err.file == str(path) and str(path) in str(err)
    assert err.field == f"row {i + 2}", (err.field, str(err))
    assert f"row {i + 2}" in str(err) and "off the shaft" in str(err)


# ================================================= 5. a large modes CSV
def test_ten_megabyte_modes_csv_loads_in_seconds(tmp_path):
    rng = np.random.default_rng(0)
    n_rotors, n_modes = 2000, 100
    # two blocks of 100 rows of full-precision numbers: one under each rotor's name but the last, the other the
    # last rotor's own (checked below); every cell is still parsed and checked, and the file is written in a
    # fraction of the time 400 000 float reprs take
    freqs = rng.uniform(10.0, 20000.0, size=(2, n_modes))
    stds = rng.uniform(0.1, 50.0, size=(2, n_modes))
    block = [[f",{m + 1},{float(freqs[b, m])!r},{float(stds[b, m])!r}" for m in range(n_modes)] for b in (0, 1)]
    lines = ["rotor,mode,frequency_hz,std_hz",
             *(f"rotor_{r:04d}{row}" for r in range(n_rotors) for row in block[r == n_rotors - 1])]
    path = tmp_path / "big_modes.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    size = path.stat().st_size
    assert 8e6 < size < 14e6, size
    start = time.perf_counter()
    try:
        got = load_modes(path)
    except InputError as err:  # a documented size limit would be acceptable if it says so clearly
        elapsed = time.perf_counter() - start
        print(f"\n{size / 1e6:.1f} MB modes CSV refused in {elapsed:.2f} s: {err}")
        assert str(path) in str(err)
        assert elapsed < 30.0
        return
    elapsed = time.perf_counter() - start
    print(f"\n{size / 1e6:.1f} MB modes CSV ({n_rotors * n_modes} rows) loaded in {elapsed:.2f} s")
    assert elapsed < 30.0
    assert len(got) == n_rotors
    last = got[f"rotor_{n_rotors - 1:04d}"]
    assert last.labels == tuple(range(1, n_modes + 1))
    assert last.frequencies_hz.tolist() == freqs[-1].tolist()
    assert last.std_hz.tolist() == stds[-1].tolist()
