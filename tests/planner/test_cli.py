"""``cdflock simulate``: strict booleans and choices, help from the docstring, ``--initial``,
``--controller``, ``--version``, logging levels and the cost estimate."""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
import logging

import numpy as np
import pytest

from planner import FlockConfig, FlockResult
from planner.cli import (
    build_simulate_parser,
    config_from_args,
    configure_logging,
    field_docs,
    main,
    make_controller,
    parse_bool,
    read_initial,
    simulate_main,
)
from planner.flock_config import ORDERS, POLICIES, TERMINALS, TOPOLOGIES


@pytest.fixture(autouse=True)
def _restore_logging():
    """The commands configure logging; leave it as it was for the other tests."""
    saved = {name: (logging.getLogger(name).level, list(logging.getLogger(name).handlers))
             for name in ("primitives", "planner", "verification", "cdflock")}
    yield
    for name, (level, handlers) in saved.items():
        logger = logging.getLogger(name)
        logger.setLevel(level)
        logger.handlers[:] = handlers


SMALL = ["--n", "4", "--k", "2", "--duration", "0.5", "--horizon", "1.0"]


def _actions():
    return {a.dest: a for a in build_simulate_parser()._actions}


@pytest.mark.parametrize("word", ["maybe", "ture", "", "2", "nope"])
def test_a_bad_boolean_is_an_error_naming_the_option_and_the_words(word, capsys):
    parser = build_simulate_parser()
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["--warm-start", word])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "argument --warm-start" in err
    assert "true/false/1/0/yes/no/on/off" in err and repr(word) in err


@pytest.mark.parametrize(("word", "value"), [("TRUE", True), ("Off", False), ("1", True),
                                             ("no", False), ("Yes", True), ("ON", True)])
def test_boolean_words_in_any_case(word, value):
    assert parse_bool(word) is value
    args = build_simulate_parser().parse_args(["--local-search", word])
    assert config_from_args(args).local_search is value


def test_fields_with_a_fixed_set_of_values_get_choices(capsys):
    actions = _actions()
    expect = {"policy": POLICIES, "order": ORDERS, "topology": TOPOLOGIES,
              "terminal": TERMINALS}
    for name, values in expect.items():
        assert tuple(actions[name].choices) == values, name
    with pytest.raises(SystemExit):
        build_simulate_parser().parse_args(["--topology", "ring"])
    assert "argument --topology: invalid choice: 'ring'" in capsys.readouterr().err


def test_every_field_has_help_from_the_docstring():
    actions = _actions()
    docs = field_docs()
    for field in dataclasses.fields(FlockConfig):
        assert docs.get(field.name, ("", ""))[1], f"{field.name} has no description"
        text = actions[field.name].help
        assert text and not text.startswith("(default"), field.name
        start = docs[field.name][1].replace("`", "")[:20]
        assert start in text, field.name
    build_simulate_parser().format_help()  # every help string formats (no stray %)


def _write_npz(path, p, v):
    np.savez(path, positions=p, velocities=v)
    return path


@pytest.mark.parametrize("d", [2, 3])
def test_initial_from_npz_and_csv(tmp_path, d):
    rng = np.random.default_rng(1)
    p = np.arange(5 * d, dtype=float).reshape(5, d)
    v = rng.uniform(-1, 1, (5, d))
    npz = _write_npz(tmp_path / "start.npz", p, v)
    cols = ["px", "py", "pz"][:d] + ["vx", "vy", "vz"][:d]
    order = cols[::-1]  # any column order
    table = np.hstack([p, v])[:, [cols.index(c) for c in order]]
    csv = tmp_path / "start.csv"
    csv.write_text(",".join(order) + "\n" + "\n".join(",".join(repr(float(x)) for x in row)
                                                      for row in table) + "\n")
    for path in (npz, csv):
        got_p, got_v = read_initial(path)
        np.testing.assert_array_equal(got_p, p)
        np.testing.assert_array_equal(got_v, v)
        args = build_simulate_parser().parse_args(["--initial", str(path), "--k", "2"])
        cfg = config_from_args(args)
        assert cfg.n == 5  # from the file
        np.testing.assert_array_equal(cfg.initial[0], p)


def test_initial_file_errors_say_what_is_wrong(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        read_initial(tmp_path / "nothere.npz")
    (tmp_path / "x.txt").write_text("1")
    with pytest.raises(ValueError, match="must be .npz or .csv"):
        read_initial(tmp_path / "x.txt")
    np.savez(tmp_path / "bad.npz", positions=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="must hold arrays positions and velocities"):
        read_initial(tmp_path / "bad.npz")
    _write_npz(tmp_path / "shape.npz", np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"shape \(n, 2\) or \(n, 3\), got \(3, 2\) and"):
        read_initial(tmp_path / "shape.npz")
    (tmp_path / "nohead.csv").write_text("0,0,1,0\n1,1,1,0\n")
    with pytest.raises(ValueError, match="must have a header with columns px,py,vx,vy"):
        read_initial(tmp_path / "nohead.csv")
    (tmp_path / "word.csv").write_text("px,py,vx,vy\n0,0,1,0\n1,x,1,0\n")
    with pytest.raises(ValueError, match="line 3: expected numbers"):
        read_initial(tmp_path / "word.csv")
    (tmp_path / "empty.csv").write_text("px,py,vx,vy\n")
    with pytest.raises(ValueError, match="no rows"):
        read_initial(tmp_path / "empty.csv")


def test_initial_that_disagrees_with_n_is_a_parser_error(tmp_path, capsys):
    path = _write_npz(tmp_path / "s.npz", np.eye(3, 2) * 3, np.zeros((3, 2)))
    with pytest.raises(SystemExit):
        simulate_main(["--initial", str(path), "--n", "4", "--k", "2"])
    assert "initial positions must have shape (4, d)" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        simulate_main(["--initial", str(path)])
    assert "holds 3 boids, no more than the default k = 6: give --k below 3" in \
        capsys.readouterr().err


@pytest.mark.parametrize(("name", "cls"), [("planner", "HybridPlanner"),
                                           ("reynolds", "Reynolds"),
                                           ("olfati-saber", "OlfatiSaber"),
                                           ("cbf-qp", "CBFQP")])
def test_controller_option_runs_through_the_same_loop(tmp_path, name, cls, capsys):
    out = tmp_path / name
    assert simulate_main([*SMALL, "--controller", name, "--quiet", "--no-gif",
                          "--out", str(out)]) == 0
    res = FlockResult.load(out / "result")
    assert res.config["controller"] == cls
    assert res.positions.shape == (res.times.shape[0], 4, 2)
    assert f"({name})" in capsys.readouterr().out
    cfg = FlockConfig(n=4, k=2)
    ctrl = make_controller(name, cfg)
    assert (ctrl is None) == (name == "planner")
    if ctrl is not None:
        assert ctrl.R == cfg.R and ctrl.u_max == cfg.u_max


def test_unknown_controller_is_rejected(capsys):
    with pytest.raises(SystemExit):
        build_simulate_parser().parse_args(["--controller", "boids"])
    assert "invalid choice: 'boids'" in capsys.readouterr().err


def test_version(capsys):
    expected = f"cdflock {importlib.metadata.version('cdflock')}"
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == expected
    with pytest.raises(SystemExit):
        main(["simulate", "--version"])
    assert capsys.readouterr().out.strip() == expected


@pytest.mark.parametrize(("flags", "level"), [([], logging.INFO), (["--quiet"], logging.WARNING),
                                              (["--verbose"], logging.DEBUG)])
def test_quiet_and_verbose_set_the_log_level(flags, level, monkeypatch):
    seen = {}
    import planner.cli as cli

    real = cli.configure_logging

    def spy(**kw):
        handler = real(**kw)
        seen["level"] = logging.getLogger("planner").level
        return handler

    monkeypatch.setattr(cli, "configure_logging", spy)
    assert simulate_main([*SMALL, "--controller", "reynolds", *flags]) == 0
    assert seen["level"] == level
    configure_logging(quiet=True)


def test_the_cost_estimate_is_shown_before_and_after_the_first_step(capsys):
    configure_logging()
    try:
        assert simulate_main([*SMALL, "--controller", "reynolds"]) == 0
    finally:
        configure_logging(quiet=True)
    err = capsys.readouterr().err
    assert "cdflock: simulating 4 boids over 0.5 s: 4 steps of 0.125 s" in err
    assert "expected wall time about" in err
    assert err.index("simulating 4 boids") < err.index("expected wall time")


def test_quiet_shows_no_estimate_and_no_bar(capsys):
    assert simulate_main([*SMALL, "--controller", "reynolds", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "expected wall time" not in err and "step/s" not in err


def test_report_names_the_controller(tmp_path):
    simulate_main([*SMALL, "--controller", "reynolds", "--quiet", "--no-gif", "--out",
                   str(tmp_path)])
    assert "controller Reynolds" in (tmp_path / "report.md").read_text()
    assert json.loads((tmp_path / "result.json").read_text())
