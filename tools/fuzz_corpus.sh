#!/usr/bin/env bash
# Builds the fuzzers' seed corpora into DIR (default build-fuzz/corpus), one folder per target:
#   fuzz_osm_map    the shared Lanelet2 maps (../shared/data, when present)
#   fuzz_json_map   the built-in maps (engine/map/maps/) and the JSON examples of docs/map_format.md
#   fuzz_track_csv  the first 40 rows of every shared recording, and a small synthetic file
#   fuzz_config     the JSON examples of docs/config.md and a few hand-written configurations
#   fuzz_c_api      a few call programs (bytes) that create, update, predict and read
# Nothing here is committed: the corpora are rebuilt from the sources on every run.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-build-fuzz/corpus}"
shared="${INTERPLAY_SHARED_DATA:-../shared/data}"
mkdir -p "$out"/{fuzz_osm_map,fuzz_json_map,fuzz_track_csv,fuzz_config,fuzz_c_api}

# The fenced ```json blocks of a Markdown file, one file each: json_blocks FILE PREFIX DIR
json_blocks() {
  awk -v dir="$3" -v prefix="$2" '/^```json/ { n++; f = sprintf("%s/%s_%d.json", dir, prefix, n); on = 1; next }
       /^```/ { on = 0; next } on { print > f }' "$1"
}

if [ -d "$shared/interaction/maps" ]; then
  find "$shared/interaction/maps" "$shared/lanelet2" -name '*.osm' -exec cp {} "$out/fuzz_osm_map/" \;
else
  echo "fuzz_corpus: no shared maps at $shared; fuzz_osm_map starts from a hand-written map" >&2
fi
cat > "$out/fuzz_osm_map/tiny.osm" <<'OSM'
<?xml version="1.0"?>
<osm version="0.6">
  <node id="1" lat="0.0" lon="0.0"><tag k="local_x" v="0"/><tag k="local_y" v="0"/></node>
  <node id="2" lat="0.0" lon="0.0"><tag k="local_x" v="50"/><tag k="local_y" v="0"/></node>
  <node id="3" lat="0.0" lon="0.0"><tag k="local_x" v="0"/><tag k="local_y" v="3.5"/></node>
  <node id="4" lat="0.0" lon="0.0"><tag k="local_x" v="50"/><tag k="local_y" v="3.5"/></node>
  <way id="10"><nd ref="1"/><nd ref="2"/><tag k="type" v="line_thin"/></way>
  <way id="11"><nd ref="3"/><nd ref="4"/><tag k="type" v="line_thin"/></way>
  <relation id="100"><member type="way" ref="11" role="left"/><member type="way" ref="10" role="right"/>
    <tag k="type" v="lanelet"/><tag k="subtype" v="road"/></relation>
</osm>
OSM

cp engine/map/maps/*.json "$out/fuzz_json_map/"
json_blocks docs/map_format.md doc "$out/fuzz_json_map"

if [ -d "$shared/interaction/tracks" ]; then
  find "$shared/interaction/tracks" -name '*.csv' | sort | while read -r f; do
    head -n 41 "$f" > "$out/fuzz_track_csv/$(basename "$(dirname "$f")")_$(basename "$f")"
  done
fi
{
  echo "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width"
  for f in 1 2 3 5 4; do echo "1,$f,$((f * 100)),car,1.0,$f.5,0,5,1.57,4.5,1.8"; echo "2,$f,$((f * 100)),truck,$f,-1.75,6,0,0,9,2.5"; done
} > "$out/fuzz_track_csv/synthetic.csv"

json_blocks docs/config.md doc "$out/fuzz_config"
echo '{"preset": "paper"}' > "$out/fuzz_config/paper.json"
echo '{"preset": "interaction", "particles": 200, "seed": 7, "threads": 1}' > "$out/fuzz_config/interaction.json"
echo '{"measurement_noise": {"x_m": 0.5, "y_m": 0.5, "theta_rad": 0.1, "v_mps": 0.5}}' > "$out/fuzz_config/noise.json"

# Call programs: op bytes as fuzz_c_api.cpp decodes them (0 create, 2-4 update, 6 predict, 7-9 read,
# 10 diagnostics and budget, 11 a dead handle, 1 destroy).
printf '\x00\x00\x01\x00\x01\x02\x03\x10\x50\x50\x10\x40\x50\x60\x01\x00\x00\x02\x03\x10\x50\x50\x10\x40\x50\x60\x01\x00\x00\x06\x0a\x00\x04\x00\x07\x01\x01\x01\x00\x09\x01\x01' \
  > "$out/fuzz_c_api/create_update_predict_read"
printf '\x00\x00\x01\x00\x01\x00\x01\x00\x0b\x01\x00\x00\x0a\x01\x05\x10\x01' > "$out/fuzz_c_api/destroy_then_dead_handle"
for d in "$out"/*/; do echo "fuzz_corpus: $(ls "$d" | wc -l) seeds in $d"; done
