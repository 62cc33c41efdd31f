#!/usr/bin/env bash
# Builds the working corpora in fuzz/corpus/<target>/ (ignored by git) from the committed seeds
# in fuzz/seeds/<target>/, the sample recordings and, where present, the real recordings in
# ../shared/data. Large recordings are cut to their first 64 KiB: enough for several chunks,
# small enough for libFuzzer to mutate quickly (a cut file has lost its summary or index, so it
# drives the unindexed paths; the seeds cover the indexed ones).
#
#   fuzz/seed.sh            # then: cargo fuzz run <target> fuzz/corpus/<target> fuzz/seeds/<target>
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
shared=$root/../shared/data
cut=$((64 * 1024))

for target in decode_messages read_mcap read_bag read_db3 read_rosbag2 load_profile read_faults; do
  mkdir -p "$here/corpus/$target"
  cp "$here/seeds/$target/"* "$here/corpus/$target/"
done

# head -c: the first $cut bytes, or the whole file when it is smaller.
for f in "$root"/sample_data/*.mcap; do
  [ -e "$f" ] || continue
  head -c "$cut" "$f" > "$here/corpus/read_mcap/sample-$(basename "$f")"
done

if [ -d "$shared" ]; then
  [ -f "$shared/jackal_imu_odom.bag" ] &&
    head -c "$cut" "$shared/jackal_imu_odom.bag" > "$here/corpus/read_bag/jackal-head.bag"
  [ -f "$shared/jackal_imu_odom_ros1.mcap" ] &&
    head -c "$cut" "$shared/jackal_imu_odom_ros1.mcap" > "$here/corpus/read_mcap/jackal-ros1-head.mcap"
  for f in "$shared"/jackal_imu_odom/*.mcap; do
    [ -e "$f" ] || continue
    head -c "$cut" "$f" > "$here/corpus/read_mcap/jackal-rosbag2-head.mcap"
  done
else
  echo "seed.sh: $shared is absent; the corpora hold the committed seeds and sample_data only" >&2
fi

for target in decode_messages read_mcap read_bag read_db3 read_rosbag2 load_profile read_faults; do
  echo "$target: $(ls "$here/corpus/$target" | wc -l) inputs, $(du -sh "$here/corpus/$target" | cut -f1)"
done
