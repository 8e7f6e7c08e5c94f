# Per episode of a clip `ddpgfd eval --trace` file: the first step whose mean
# tip is below z = 32 mm in the socket's frame (the slot's mouth is at 30),
# then how many steps lift (z up > 1 mm) and press (z down > 1 mm), the
# deepest z, and the widest prong spread from rest (prong_p - (-0.1) +
# 0.1 - prong_n, rad). Columns: 15 offset_z_mm, 16 prong_p, 17 prong_n.
# Usage: awk -F, -f mouth.awk trace.csv
function flush() {
  if (pe >= 0) printf "episode %d: %d steps, at the mouth from step %d, then %d lifts, %d presses, deepest z %.1f mm, widest spread %.3f rad\n", pe, n, arr, lifts, presses, mz, ms
}
BEGIN { pe = -1 }
NR > 1 {
  e = $1 + 0; z = $15 + 0
  if (e != pe) { flush(); n = 0; arr = -1; lifts = 0; presses = 0; mz = 1e9; ms = 0 }
  else if (arr >= 0) { if (z > pz + 1) lifts++; else if (z < pz - 1) presses++ }
  if (arr < 0 && z < 32) arr = $2
  if (z < mz) mz = z
  spread = ($16 + 0.1) + (0.1 - $17); if (spread > ms) ms = spread
  pz = z; pe = e; n++
}
END { flush() }
