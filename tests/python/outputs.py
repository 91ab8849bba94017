#!/usr/bin/env python3
"""fullcar's files read by the readers our users use: pandas, polars and
pyarrow. Writes small tables with the binary given, runs the lines of
docs/OUTPUTS.md's "Loading" section as written, and checks the documented
types (a number column empty for more than polars' 100 inferred rows, the
Parquet booleans and integers). Run by .ci/run:

    python3 tests/python/outputs.py target/release/fullcar
"""
import os
import subprocess
import sys
import tempfile
import textwrap

import pandas as pd
import polars as pl
import pyarrow.parquet as pq

HERE = os.path.dirname(os.path.abspath(__file__))
DOC = os.path.join(HERE, "..", "..", "docs", "OUTPUTS.md")


def fullcar(binary, *args):
    subprocess.run([binary, *args, "-q"], check=True, capture_output=True)


def loading_section():
    """The indented code of docs/OUTPUTS.md's "## Loading", dedented."""
    text = open(DOC, encoding="utf-8").read()
    section = text.split("## Loading", 1)[1].split("\n## ", 1)[0]
    blocks, block = [], []
    for line in section.splitlines():
        if line.startswith("    "):
            block.append(line)
        elif block and not line.strip():
            block.append("")
        elif block:
            blocks.append(textwrap.dedent("\n".join(block)))
            block = []
    if block:
        blocks.append(textwrap.dedent("\n".join(block)))
    assert blocks, "no code in the Loading section"
    return "\n".join(blocks)


def main(binary):
    binary = os.path.abspath(binary)
    with tempfile.TemporaryDirectory() as d:
        os.chdir(d)
        # 101 period-1 rows: no exponent in any of them (polars' trap).
        sweep = ["sweep", "--from", "1", "--to", "1.5", "--step", "0.005", "--direction", "up", "--backend", "cpu"]
        fullcar(binary, *sweep, "--out", "sweep.csv")
        fullcar(binary, *sweep, "--out", "sweep.parquet")
        bif = ["bifurcation", "--from", "1.4", "--to", "2", "--count", "4", "--max-periods", "300", "--backend", "cpu"]
        fullcar(binary, *bif, "--out", "bif.csv")
        fullcar(binary, *bif, "--out", "bif.parquet")
        fullcar(binary, "chaos-map", "--x", "d_n:0.5:1.5:3", "--y", "frequency:3:4:2",
                "--max-periods", "300", "--backend", "cpu", "--out", "chaos.parquet")
        fullcar(binary, "ride", "--speed", "10", "--realizations", "2", "--backend", "cpu",
                "--out", "ride.parquet")

        fullcar(binary, "basin", "--x", "z_s:-0.05:0.05:2", "--y", "z_s_dot:-0.2:0.2:2",
                "--max-periods", "300", "--backend", "cpu", "--out", "basin.csv")
        fullcar(binary, "sensitivity", "--count", "3", "--params", "k_sf", "--max-periods", "300",
                "--backend", "cpu", "--out", "sens.csv")
        fullcar(binary, "simulate", "--periods", "2", "--derived", "--out", "traj.csv")
        fullcar(binary, "poincare", "--frequency", "2", "--points", "5", "--backend", "cpu",
                "--out", "points.csv")
        fullcar(binary, "ride", "--speed", "10", "--realizations", "2", "--backend", "cpu",
                "--out", "ride.csv")

        # Every CSV: its words are text, and every other column reads as a
        # number in pandas, and in polars where its values are given.
        words = {"direction", "class", "exponent_sign", "start", "status", "comfort", "key",
                 "composition", "class_before", "class_after", "converged", "from_by", "to_by"}
        tables = sorted(f for f in os.listdir(".") if f.endswith(".csv"))
        assert len(tables) == 13, tables
        for name in tables:
            frame = pd.read_csv(name)
            for column in frame.columns:
                # A table without rows (no jump, no band) has no values to type.
                if column in words or frame.empty:
                    continue
                assert pd.api.types.is_numeric_dtype(frame[column]), (name, column, frame[column].dtype)
            numbers = {c: pl.Float64 for c in frame.columns if c not in words}
            typed = pl.read_csv(name, schema_overrides=numbers)
            assert typed.height == len(frame), name

        scope = {}
        exec(compile(loading_section(), "docs/OUTPUTS.md (Loading)", "exec"), scope)
        assert len(scope["rows"]) == 101, len(scope["rows"])
        assert scope["per_value"].height == 4, scope["per_value"]
        assert scope["table"].num_rows == 6, scope["table"].num_rows

        # The documented types, CSV and Parquet alike.
        csv = pd.read_csv("sweep.csv")
        assert csv["lyapunov"].isna().all() and csv["lyapunov"].dtype == "float64"
        assert csv["periods"].dtype == "int64" and pd.api.types.is_string_dtype(csv["class"])
        swept = scope["sweep"]
        assert swept.schema["lyapunov"] == pl.Float64, swept.schema
        assert swept.schema["periods"] == pl.Int64 and swept.schema["frequency"] == pl.Float64
        parquet = pl.read_parquet("sweep.parquet")
        assert parquet.schema["lyapunov"] == pl.Float64, parquet.schema
        assert parquet.schema["periods"] == pl.Int64 and parquet.schema["class"] == pl.String
        assert parquet.drop("exponent_sign").equals(swept.drop("exponent_sign")), (
            "the Parquet rows are not the CSV's"
        )
        ride = pl.read_parquet("ride.parquet")
        assert ride.schema["converged"] == pl.Boolean and ride.schema["seed"] == pl.Int64, ride.schema
        chaos = scope["table"].schema
        assert str(chaos.field("class").type) in ("string", "large_string") and str(chaos.field("lyapunov").type) == "double"
        print(f"tests/python/outputs.py: pandas {pd.__version__}, polars {pl.__version__}, "
              f"pyarrow: {len(tables)} CSVs and 4 Parquet files "
              "read with their documented types")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "target/release/fullcar")
