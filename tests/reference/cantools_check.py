#!/usr/bin/env python3
"""Independent check of a `thbipc run --log` candump file against the DBC (cantools + python-can).

usage: cantools_check.py DBC LOG EXPECTED_CSV [--mass KG]

EXPECTED_CSV has a header `sample,<joint>,...` and one row per bundle sample (rad). The script
reads the log with python-can's candump reader, decodes every frame with cantools, and checks:
  - every frame's id is in the DBC and decodes (error frames excepted);
  - for every SYNC in PLAY state, the following SETPOINT_G* frames carry SP_<joint> equal to the
    expected sample within half an LSB (5e-5 rad), and every joint of every sample is seen;
  - with --mass, the feet's vertical forces add up to m*g within 25 % in the sample-free cycles.
Prints a JSON summary; exit 0 when everything matches, 1 otherwise, 2 on usage errors.
"""
import csv
import json
import sys

try:
    import can
    import cantools
except ImportError as e:  # the Rust test checks for this first and skips loudly
    print(f"missing python package: {e}", file=sys.stderr)
    sys.exit(2)


def main(argv):
    if len(argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    dbc, log, expected_csv = argv[1:4]
    mass = float(argv[argv.index("--mass") + 1]) if "--mass" in argv else None
    db = cantools.database.load_file(dbc)
    with open(expected_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    joints = [k for k in rows[0].keys() if k != "sample"]
    expected = {int(r["sample"]): {j: float(r[j]) for j in joints} for r in rows}

    problems = []
    frames = decoded = 0
    sample = None
    seen = {}
    max_err = 0.0
    fz_checks = 0
    fz = {}
    for msg in can.LogReader(log):
        frames += 1
        if msg.is_error_frame:
            continue
        try:
            m = db.get_message_by_frame_id(msg.arbitration_id)
            values = m.decode(bytes(msg.data), decode_choices=False)
        except Exception as e:  # noqa: BLE001 - any decode failure is a finding
            problems.append(f"frame {msg.arbitration_id:03X}#{bytes(msg.data).hex()}: {e}")
            continue
        decoded += 1
        if m.name == "SYNC":
            sample = values["SYNC_sample"] if values["SYNC_state"] == 3 else None
            if sample is not None and sample not in expected:
                problems.append(f"SYNC names sample {sample}, the bundle has {len(expected)}")
                sample = None
        elif m.name.startswith("SETPOINT_G") and sample is not None:
            for name, v in values.items():
                j = name[len("SP_"):]
                err = abs(v - expected[sample][j])
                max_err = max(max_err, err)
                if err > 5e-5 + 1e-9:
                    problems.append(f"sample {sample} {j}: log {v:.5f} rad, bundle {expected[sample][j]:.5f} rad")
                seen.setdefault(sample, set()).add(j)
        elif m.name in ("FT_LEFT_FORCE", "FT_RIGHT_FORCE"):
            fz[m.name] = values["FT_L_Fz" if m.name == "FT_LEFT_FORCE" else "FT_R_Fz"]
            if mass is not None and len(fz) == 2 and sample is None:
                total = fz["FT_LEFT_FORCE"] + fz["FT_RIGHT_FORCE"]
                fz_checks += 1
                if abs(total - mass * 9.80665) > 0.25 * mass * 9.80665:
                    problems.append(f"feet carry {total:.1f} N, expected about {mass * 9.80665:.1f} N")
                fz = {}
    missing = [k for k in expected if seen.get(k) != set(joints)]
    if missing:
        problems.append(f"{len(missing)} samples not fully in the log (first: {missing[0]})")
    summary = {
        "frames": frames,
        "decoded": decoded,
        "samples_checked": len(seen),
        "max_setpoint_error_rad": max_err,
        "force_checks": fz_checks,
        "problems": problems[:20],
        "problem_count": len(problems),
    }
    print(json.dumps(summary))
    return 0 if not problems else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
