#!/usr/bin/env python3
"""Validates mchmm_eval_tosca result files against docs/tosca_result.schema.json.

Usage: scripts/validate_results.py RESULT.json [...]   (exit 1 when one does not validate)
"""
import json
import pathlib
import sys

import jsonschema

SCHEMA = pathlib.Path(__file__).resolve().parent.parent / "docs" / "tosca_result.schema.json"


def main(paths):
    schema = json.loads(SCHEMA.read_text())
    bad = 0
    for path in paths:
        try:
            jsonschema.validate(json.loads(pathlib.Path(path).read_text()), schema)
            print(f"ok      {path}")
        except (jsonschema.ValidationError, json.JSONDecodeError, OSError) as e:
            bad += 1
            print(f"INVALID {path}: {getattr(e, 'message', e)}")
    return 1 if bad or not paths else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
