"""The Python package against the `afm` command's JSON (the same files, options and
keys), on the shipped data and the real instrument files; zero-copy views, exceptions
with their fields, and the GIL released while files are parsed and analysed."""

import glob
import json
import os
import subprocess
import threading

import numpy
import pytest

import afm

SOURCE = os.environ["AFM_SOURCE_DIR"]
AFM_BIN = os.environ["AFM_BIN"]
SHARED = os.environ.get("AFM_SHARED_DIR", os.path.join(SOURCE, "..", "shared"))
REAL = os.path.join(SHARED, "data", "real")
CAMPAIGN = sorted(glob.glob(os.path.join(SOURCE, "data", "thesis-campaign", "*")))
SILICA = os.path.join(SOURCE, "data", "samples", "silica-sample.csv")


def cli_json(*args):
    r = subprocess.run([AFM_BIN, "pulloff", *args, "--json"], capture_output=True, text=True)
    assert r.returncode in (0, 3), r.stderr
    return json.loads(r.stdout)


def test_pulloff_of_one_curve_is_the_cli_curve():
    d = afm.pulloff(next(afm.open(SILICA))).to_dict()
    assert d == cli_json(SILICA)["curves"][0]
    assert d["ok"] and d["pulloff_force_N"] > 0


def test_campaign_is_the_cli_json():
    c = afm.analyze_campaign(CAMPAIGN, group_by=["sample"])
    assert c.to_dict() == cli_json(*CAMPAIGN, "--group-by", "sample")
    pc = [g for g in c.to_dict()["groups"] if g["key"] == "PC"][0]
    assert [p["label"] for p in pc["populations"]] == ["A", "B"]


def test_campaign_options_are_the_cli_options():
    c = afm.analyze_campaign(CAMPAIGN[:40], group_by=["sample", "file"], coverage="z", populations=1,
                             contact_method="piecewise", threads=1)
    assert c.to_dict() == cli_json(*CAMPAIGN[:40], "--group-by", "sample,file", "--coverage", "z",
                                   "--populations", "1", "--contact-method", "piecewise", "--threads", "1")


def real_files():
    if not os.path.isdir(REAL):
        if os.environ.get("CI") == "true":
            raise AssertionError(f"{REAL} is missing (CI=true)")
        return []
    out = []
    for f in sorted(glob.glob(os.path.join(REAL, "**", "*"), recursive=True)):
        if os.path.isfile(f) and not f.endswith((".md", ".json")):
            out.append(f)
    return out


@pytest.mark.parametrize("path", real_files() or [pytest.param(None, marks=pytest.mark.skip("no ../shared"))])
def test_real_file_is_the_cli_json(path):
    r = subprocess.run([AFM_BIN, "pulloff", path, "--json"], capture_output=True, text=True)
    if r.returncode not in (0, 3):
        with pytest.raises(afm.Error):
            c = afm.analyze_campaign([path])
            if c.errors:
                raise afm.Error(c.errors[0][1])
        return
    assert afm.analyze_campaign([path]).to_dict() == json.loads(r.stdout)


def test_channels_are_views_not_copies():
    curve = next(afm.open(SILICA))
    seg = curve.segments[0]
    a, b = seg.z_m, seg.z_m
    assert not a.flags.owndata
    assert a.__array_interface__["data"][0] == b.__array_interface__["data"][0]
    assert seg.deflection_m.__array_interface__["data"][0] == seg.deflection_m.__array_interface__["data"][0]
    del curve  # the arrays keep the curve's memory alive
    assert numpy.isfinite(a).all() and len(a) == len(seg)
    assert seg.kind == "approach"


def test_metadata_is_si():
    m = next(afm.open(SILICA)).metadata
    assert m["spring_constant_N_per_m"] > 0


def test_parse_error_has_its_fields(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("# afm-curve: 1\n# spring_constant: 0.485 N/m\nsegment,z_nm,deflection_nm\napproach,1,x\n")
    with pytest.raises(afm.ParseError) as e:
        next(afm.open(str(bad)))
    assert e.value.path == str(bad)
    assert e.value.line == 4
    assert "bad.csv" in str(e.value)


def test_missing_metadata_and_bad_arguments(tmp_path):
    no_k = tmp_path / "no_k.csv"
    no_k.write_text("# afm-curve: 1\nsegment,z_nm,deflection_nm\napproach,1,0.5\napproach,2,0.6\napproach,3,0.7\n"
                    "retract,3,0.7\nretract,2,0.6\nretract,1,0.5\n")
    seg = next(afm.open(str(no_k))).segments[0]
    assert list(seg.deflection_m) == pytest.approx([0.5e-9, 0.6e-9, 0.7e-9])
    with pytest.raises(afm.MissingMetadata) as e:
        seg.force_N
    assert e.value.quantity == "spring constant"
    curve = next(afm.open(SILICA))
    with pytest.raises(ValueError):
        afm.pulloff(curve, contact_method="nonsense")
    with pytest.raises(ValueError):
        afm.analyze_campaign(CAMPAIGN[:2], group_by=[])
    with pytest.raises(afm.Error):
        afm.open("/nonexistent/file.csv")


def test_bad_file_in_a_campaign_costs_only_itself(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("not a curve\n")
    c = afm.analyze_campaign([CAMPAIGN[0], str(bad), CAMPAIGN[1]])
    assert len(c.curves) == 2
    assert len(c.errors) == 1 and c.errors[0][0] == str(bad)


def test_the_gil_is_released_during_analysis():
    # A Python thread counts while the campaign is analysed: with the GIL held for the
    # whole analysis it could not run at all.
    count = 0
    stop = threading.Event()

    def counter():
        nonlocal count
        while not stop.is_set():
            count += 1

    t = threading.Thread(target=counter)
    t.start()
    before = count
    afm.analyze_campaign(CAMPAIGN, threads=1)
    during = count - before
    stop.set()
    t.join()
    assert during > 1000, during
