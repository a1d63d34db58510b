#!/usr/bin/env python3
"""Prints the scalars of a TensorBoard log directory as TensorBoard itself reads them.

    scripts/tensorboard_scalars.py DIR

DIR is a folder with event files (a run's learner/ or report/). Prints one JSON object:
{"tag": [[step, value], ...], ...}. Reads with the `tensorboard` package's own event
reader, so what it prints is what `tensorboard --logdir` shows. Exits 3 when the package
is missing (python3 -m pip install tensorboard).
"""
import json
import sys

if len(sys.argv) != 2 or sys.argv[1] in ("-h", "--help"):
    print(__doc__.strip(), file=sys.stderr)
    sys.exit(2)
try:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
except ImportError as e:
    print(f"tensorboard_scalars.py: the tensorboard package is missing ({e}); "
          "install it with: python3 -m pip install tensorboard", file=sys.stderr)
    sys.exit(3)

acc = EventAccumulator(sys.argv[1], size_guidance={"scalars": 0})
acc.Reload()
print(json.dumps({tag: [[e.step, e.value] for e in acc.Scalars(tag)]
                  for tag in acc.Tags()["scalars"]}))
