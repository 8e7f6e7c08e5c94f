# Per clip `ddpgfd eval --trace` file of a policy file holding its critic:
# the steps above the slot's mouth and at it (offset_z_mm < 32; the mouth is
# at 30), the mouth's split by the shoulder's command (press a1 > 0.2, lift
# a1 < -0.2, hold between), each with the mean Q(s, a), mean |dQ/da| and the
# mean dQ/da1 (> 0: the critic would press harder) and a1.
# Columns: 4 a1, 15 offset_z_mm, 18 q, 19..25 dq_da0..6.
# Usage: awk -F, -f critic.awk trace.csv
function add(k,   s, i) {
  n[k]++; q[k] += $18; g1[k] += $20; a1[k] += $4
  s = 0; for (i = 0; i < 7; i++) s += $(19 + i) * $(19 + i)
  g[k] += sqrt(s)
}
NR > 1 {
  if ($15 + 0 >= 32) { add("above the mouth"); next }
  add("at the mouth")
  add(($4 > 0.2) ? "  press" : (($4 < -0.2) ? "  lift" : "  hold"))
}
END {
  split("above the mouth|at the mouth|  press|  hold|  lift", order, "|")
  for (j = 1; j <= 5; j++) {
    k = order[j]
    if (n[k]) printf "%s: %d steps, Q %.2f, |dQ/da| %.2f, dQ/da1 %+.2f, a1 %+.2f\n", k, n[k], q[k]/n[k], g[k]/n[k], g1[k]/n[k], a1[k]/n[k]
  }
}
