"""Drift guard: today's campaigns and command line give bit for bit the rows and JSON that
the code wrote before the "One house" restructuring (tests/data/golden/, written from
commit ee67202). This guards behaviour against refactoring; it is not physical validation.
"""

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from bladestrike.campaign import read_campaign, read_strikes, run_campaign
from bladestrike.scene import load_scene

GOLDEN = Path(__file__).parent / "data" / "golden"
SCENES = ("restitution", "contact", "pulse", "flock")


@pytest.mark.parametrize("name", SCENES)
def test_campaign_rows_are_bit_for_bit_those_written_before(name, tmp_path):
    out = tmp_path / name
    run_campaign(load_scene(GOLDEN / f"{name}.toml"), out, chunk_size=512)
    expected = pd.read_parquet(GOLDEN / f"{name}.parquet")
    pd.testing.assert_frame_equal(read_campaign(out), expected, check_exact=True)
    if name == "flock":
        pd.testing.assert_frame_equal(read_strikes(out),
                                      pd.read_parquet(GOLDEN / "flock_strikes.parquet"),
                                      check_exact=True)


@pytest.mark.parametrize("case", json.loads((GOLDEN / "cli.json").read_text()),
                         ids=lambda c: " ".join(c["args"][:1] + c["args"][-3:-1]))
def test_command_line_json_is_bit_for_bit_that_written_before(case):
    done = subprocess.run([sys.executable, "-m", "bladestrike", *case["args"]],
                          capture_output=True, text=True, check=True)
    assert json.loads(done.stdout) == case["json"]
