#!/bin/sh
# The `design` figure of issue 17 (README, "Design an arm for a task"):
# the search at --max-modules 8 on the five arm6 targets of
# examples/arm6-targets.txt, release build, all cores, stopped by
# --time-limit after LIMIT seconds (default 60). Run on a terminal (through
# `script`) so the scout's "best so far" lines and the levels show, each
# with its time since the start; the load average is printed before and
# after, since others share the machine.
set -eu
limit=${1:-60}
bin=${MODARM:-target/release/modarm}
uptime
script -qec "$bin design --targets examples/arm6-targets.txt --max-modules 8 --time-limit $limit" /dev/null | tr -d '\r'
uptime
