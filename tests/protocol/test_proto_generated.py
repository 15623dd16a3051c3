"""The generated codecs are fresh, and the generator refuses inconsistent definitions."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from proto_helpers import ROOT, CDriver

from wmrfil.protocol import messages, params

PROTOGEN = ROOT / "tools" / "protogen.py"
DEFINITION = ROOT / "protocol" / "wmr.toml"
GENERATED = [
    "firmware/proto/wmr_messages.h", "firmware/proto/wmr_messages.c",
    "firmware/proto/wmr_params.h", "firmware/proto/wmr_params.c",
    "firmware/proto/wmr_reflect.h", "firmware/proto/wmr_reflect.c",
    "host/wmrfil/protocol/messages.py", "host/wmrfil/protocol/params.py",
    "protocol/MESSAGES.md",
]


def run_protogen(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(PROTOGEN), *args], capture_output=True, text=True)


def test_generated_files_are_fresh(tmp_path: Path) -> None:
    result = run_protogen("--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    stale = [rel for rel in GENERATED if (tmp_path / rel).read_text() != (ROOT / rel).read_text()]
    assert not stale, f"stale generated files, run python3 tools/protogen.py: {stale}"


def test_check_mode_detects_a_stale_file(tmp_path: Path) -> None:
    assert run_protogen("--out", str(tmp_path)).returncode == 0
    assert run_protogen("--out", str(tmp_path), "--check").returncode == 0
    victim = tmp_path / "host/wmrfil/protocol/messages.py"
    victim.write_text(victim.read_text() + "# edited by hand\n")
    result = run_protogen("--out", str(tmp_path), "--check")
    assert result.returncode == 1 and "messages.py" in result.stderr


def _definition_with(tmp_path: Path, old: str, new: str) -> Path:
    text = DEFINITION.read_text()
    assert old in text
    path = tmp_path / "wmr.toml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old,new,complaint", [
    ("id = 0x11\n", "id = 0x10\n", "duplicate id"),
    ('{ name = "u", type = "f32"', '{ name = "u", type = "f31"', "unknown type"),
    ('name = "build_id", type = "char", unit = "text", count = 32',
     'name = "build_id", type = "char", unit = "text", count = 33',
     "frozen"),
    ("count = 11, description", "count = 12, description", "exceeds 240"),
    ("default = 500", "default = 200", "outside"),
    ("default = 500", 'default = "robot"', "a number or"),
    ('enum = "Mode"', 'enum = "Moods"', "unknown enum"),
    ('direction = "fw_to_host"', 'direction = "both"', "one sender per message"),
    ('port = "hil"', 'port = "usb"', "port must be"),
    ('port = "hil"', 'port = ["hil", "usb"]', "port must be"),
    ("at_rest = true\ndescription", "at_rest = 1\ndescription", "at_rest must be"),
    ("read_only = true\ndescription", "read_only = 1\ndescription", "true or false"),
    ('unsigned_if = { action = "ENGAGE" }', 'unsigned_if = { action = "HALT" }', "not a value of EstopAction"),
    ('unsigned_if = { action = "ENGAGE" }', 'unsigned_if = { act = "ENGAGE" }', "names no field"),
    ('signed = true\nunsigned_if = { action = "ENGAGE" }', 'unsigned_if = { action = "ENGAGE" }',
     "exception to signed = true"),
    ('{ name = "u", type = "f32", unit = "m/s",', '{ name = "u", type = "f32",', "unit missing"),
    ('name = "param_storage"\ntype = "ENUM"\nunit = "1"\n', 'name = "param_storage"\ntype = "ENUM"\n', "unit missing"),
    ('type = "RefSample", count = 11,', 'type = "RefSample", unit = "m", count = 11,', "no unit of its own"),
])
def test_generator_refuses_bad_definitions(tmp_path: Path, old: str, new: str, complaint: str) -> None:
    bad = _definition_with(tmp_path, old, new)
    result = run_protogen("--definition", str(bad), "--out", str(tmp_path / "out"))
    assert result.returncode == 2
    assert complaint in result.stderr


def test_definition_hash_tracks_meaning_not_prose(tmp_path: Path) -> None:
    prose = _definition_with(tmp_path, "Firmware time since boot (wraps).", "Reworded.")
    out = tmp_path / "prose"
    assert run_protogen("--definition", str(prose), "--out", str(out)).returncode == 0
    assert f"DEFINITION_HASH = 0x{messages.DEFINITION_HASH:08X}" in (out / GENERATED[6]).read_text()
    (tmp_path / "b").mkdir()
    changed = _definition_with(tmp_path / "b", "default = 500", "default = 400")
    out2 = tmp_path / "changed"
    assert run_protogen("--definition", str(changed), "--out", str(out2)).returncode == 0
    assert f"DEFINITION_HASH = 0x{messages.DEFINITION_HASH:08X}" not in (out2 / GENERATED[6]).read_text()


def test_c_and_python_tables_agree(c_driver: CDriver) -> None:
    lines = c_driver.call("T")
    head = lines[0].split()
    assert head == ["H", str(messages.PROTOCOL_VERSION), f"{messages.DEFINITION_HASH:08x}"]
    c_msgs = {int(p[1]): p[2:] for p in (ln.split() for ln in lines if ln.startswith("M "))}
    assert set(c_msgs) == set(messages.MESSAGES)
    for msg_id, cls in messages.MESSAGES.items():
        direction = {"host_to_fw": "0", "fw_to_host": "1"}[cls.DIRECTION]
        port = str(sum(1 << ("host", "hil").index(p) for p in cls.PORTS))  # wmr_msg_info_t.ports
        assert c_msgs[msg_id] == [cls.NAME, str(cls.SIZE), f"{cls.CRC_EXTRA:08x}", str(int(cls.FROZEN)),
                                  direction, port, str(int(cls.AT_REST))]
        assert cls._STRUCT.size == cls.SIZE
    c_params = [ln.split()[1:] for ln in lines if ln.startswith("Q ")]
    assert len(c_params) == len(params.PARAMS)
    import struct
    for row, spec in zip(c_params, params.PARAMS):
        # a robot parameter has no protocol default: C's row holds 0 (what wmr_params_defaults sets)
        bits = [struct.pack("<f", v)[::-1].hex() for v in (spec.min, spec.max, spec.default or 0.0)]
        assert row == [str(spec.id), spec.name, str(int(spec.type)), *bits, str(int(spec.locked_while_moving)),
                       str(int(spec.read_only)), str(int(spec.default is None))]


def test_parameter_table_is_what_the_team_agreed() -> None:
    by_name = params.PARAMS_BY_NAME
    expected = ["kx", "ky", "lx", "ly", "a", "wheel_radius", "track", "counts_per_rev", "u_max",
                "w_max", "du_max", "dw_max", "pd_kp", "pd_kd", "pd_kff", "mrac_gamma", "mrac_sigma",
                "mrac_mode", "cmd_timeout_ms", "nn_enable", "param_storage"]
    assert [p.name for p in params.PARAMS] == expected
    assert [p.id for p in params.PARAMS] == list(range(len(expected)))
    f32 = lambda x: __import__("struct").unpack("<f", __import__("struct").pack("<f", x))[0]  # noqa: E731
    assert by_name["kx"].default == 4.0 and by_name["ky"].default == 5.0 and by_name["kx"].max == 5.0 and by_name["kx"].min > 0
    assert by_name["lx"].default == f32(0.1) and by_name["mrac_gamma"].default == 5.0
    # the robot's parameters take their default from the robot file (generated/robot_params.h)
    assert [p.name for p in params.PARAMS if p.default is None] == expected[4:15]
    assert by_name["cmd_timeout_ms"].default == 500 and by_name["mrac_mode"].max == 2
    assert by_name["param_storage"].min == 0 and by_name["param_storage"].max == 1
    for p in params.PARAMS:
        assert len(p.name) <= 16 and re.match(r"^[a-z_]+$", p.name)
