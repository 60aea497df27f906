#!/bin/sh
# table_text.sh FILE.h5 [GROUP]: the deterministic content of an icedem table as text (every
# column of /GROUP, default /table, but the wall and elapsed times), for cmp between two runs: the file
# itself differs in its wall times and hence in its row checksums.
set -eu
file=$1
group=${2:-table}
for col in $(h5ls "$file/$group" | awk '{print $1}'); do
  case $col in wall_s | elapsed_s) continue ;; esac
  echo "== $col"
  h5dump -w 0 -d "/$group/$col" "$file" | sed 1d
done
