"""Tests of ``frisbee discs``: the listing, the JSON registry round trip through a
coefficients file, and the help that documents every coefficient."""

import json
import re

import frisbee_jax as fj
from frisbee_jax.cli import main
from tests.helpers import THROW, THROW_ARG, ULTRASTAR, api_landing, run_json


def test_discs_json_round_trip_through_disc_files(tmp_path, capsys):
    # `discs --json` writes every preset, linear and tabulated, as a disc file that
    # `--disc PATH:NAME` (and fj.discs.load_disc) reads back: the same disc flies the same.
    registry_file = tmp_path / "discs" / "registry.json"
    assert main(["discs", "--json", str(registry_file)]) == 0
    out = capsys.readouterr().out
    for name in fj.discs.DISC_PRESETS:
        assert re.search(rf"^{re.escape(name)}\b", out, re.M), name
    registry = json.loads(registry_file.read_text())
    assert list(registry) == list(fj.discs.DISC_PRESETS)
    for name, entry in registry.items():
        preset = fj.disc_preset(name)
        assert entry == fj.discs.disc_to_json(preset)
        back = fj.discs.load_disc(registry_file, name)
        assert (back.source, back.notes) == (preset.source, preset.notes)
        if "coefficients" in entry:  # json round-trips float64 exactly (repr)
            assert back.coefficients == preset.coefficients
    preset, _ = run_json(tmp_path, capsys, "--disc", "ultrastar", "--throw", THROW_ARG)
    back, _ = run_json(
        tmp_path, capsys, "--disc", f"{registry_file}:ultrastar", "--throw", THROW_ARG
    )
    assert preset["landing"] == api_landing() == back["landing"]

    # The older coefficients file holds coefficients only and flies the Table 2 disc,
    # while the ultrastar preset flies the thesis' own disc: about 1 m apart here.
    file = tmp_path / "my-ultrastar.json"
    file.write_text(json.dumps(registry["ultrastar"]["coefficients"]))
    from_file, _ = run_json(tmp_path, capsys, "--disc", str(file), "--throw", THROW_ARG)
    on_table2 = fj.simulate(THROW.to_state(), ULTRASTAR.coefficients, fj.Disc())
    assert from_file["landing"] == {
        "t": float(on_table2.t_final), "x": float(on_table2.y_final[0]),
        "y": float(on_table2.y_final[1]),
    }  # fmt: skip
    assert abs(from_file["landing"]["x"] - preset["landing"]["x"]) > 0.5


def test_discs_plot_draws_any_disc(tmp_path, capsys):
    disc_file = tmp_path / "pc.json"
    disc_file.write_text(json.dumps(fj.discs.disc_to_json(fj.disc_preset("potts-crowther"))))
    figure = tmp_path / "curves.png"
    assert (
        main(["discs", "--disc", "ultrastar", "--disc", str(disc_file), "--plot", str(figure)]) == 0
    )
    out = capsys.readouterr().out
    assert f"wrote {figure}" in out and "tables        C_L C_D C_M at 26 angles" in out
    assert figure.stat().st_size > 10_000


def test_discs_help_documents_every_coefficient_and_the_file_format(capsys):
    assert main(["discs", "--help"]) == 0
    text = capsys.readouterr().out
    for name in fj.aerodynamics.ALL_COEFFICIENT_NAMES:
        assert re.search(rf"^  {name}\s+\S.*\[", text, re.M), name  # name, meaning, [unit]
    for name, values in fj.aerodynamics.OPTIONS.items():
        assert re.search(rf"^  {name}\s+{re.escape(' | '.join(values))}", text, re.M), name
    flat = " ".join(text.split())
    assert "exactly the paper's eight keys " + " ".join(fj.aerodynamics.COEFFICIENT_NAMES) in flat
    assert "the full general set" in flat

    assert main(["simulate", "--help"]) == 0
    flat = " ".join(capsys.readouterr().out.split())
    assert "roll > 0 = right edge down" in flat and "roll < 0 is hyzer" in flat
    assert "spin < 0 = clockwise seen from above (a right-hand backhand)" in flat
    assert "0 = tailwind, 180 = headwind, 90 = blowing to the thrower's left" in flat
    assert "default ultrastar without --flight" in flat and "Angles are in radians" in flat
