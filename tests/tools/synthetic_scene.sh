# Sourced by the CLI tests: write_synthetic_scene FILE writes a synthetic scene on the built-in
# 4-way intersection in the INTERACTION layout: one vehicle northbound on the minor road, one
# eastbound on the main road, 8 s at 10 Hz.
write_synthetic_scene() {
  {
    echo "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width"
    for f in $(seq 1 80); do
      awk -v f="$f" 'BEGIN { t = f / 10; printf "1,%d,%d,car,1.75,%.3f,0,6,1.5708,4.5,1.8\n", f, f * 100, -50 + 6 * t;
                               printf "2,%d,%d,car,%.3f,-1.75,8,0,0,4.5,1.8\n", f, f * 100, -60 + 8 * t }'
    done
  } > "$1"
}
