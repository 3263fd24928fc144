"""Bag commands: ``bag_info <bag>`` (what a bag holds) and ``bag_recover <bag>`` (after kill -9).

Both print a one-paragraph reason instead of a traceback when a bag is damaged.
"""

from __future__ import annotations

import argparse
import sys

from fish_bringup.reader import BagError, bag_info
from fish_bringup.recovery import recover, scan


def info_main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="bag_info", description="Topics, counts and times of a bag.")
    parser.add_argument("bag", help="bag folder or .mcap file")
    args = parser.parse_args(argv)
    try:
        info = bag_info(args.bag)
    except BagError as err:
        print(f"bag_info: {err}", file=sys.stderr)
        return 1
    print(f"file:       {info.file}")
    print(f"duration:   {info.duration_s:.3f} s")
    print(f"start:      {info.start_ns * 1e-9:.9f} s")
    print(f"messages:   {info.message_count} in {info.chunk_count} chunk(s), compression {info.compression}")
    width = max((len(t) for t in info.topics), default=0)
    for name in sorted(info.topics):
        t = info.topics[name]
        print(f"  {name:<{width}}  {t.count:>8}  {t.type}")
    return 0


def recover_main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="bag_recover",
        description="Rewrite every complete chunk of a damaged or unfinished bag into a valid bag.",
    )
    parser.add_argument("bag", help="bag folder or .mcap file")
    parser.add_argument("-o", "--output", help="write a new bag folder here (default: repair in place)")
    parser.add_argument("-n", "--dry-run", action="store_true", help="only report what can be recovered")
    args = parser.parse_args(argv)
    try:
        if args.dry_run:
            report = scan(args.bag)
            print(f"{report.file}: {'complete' if report.complete else 'incomplete'}; {report.describe()}")
            return 0
        report, folder = recover(args.bag, args.output)
    except (OSError, ValueError) as err:
        print(f"bag_recover: {err}", file=sys.stderr)
        return 1
    state = "was complete" if report.complete else f"stopped at byte {report.stopped_at} of {report.size}"
    print(f"bag_recover: {report.file} {state}; recovered {report.describe()} into {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(recover_main())
