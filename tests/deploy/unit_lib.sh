# Shared by the tests that run the installed units' own command lines
# (units_run_test.sh, three_host_test.sh); source it after `set -euo pipefail`.

# overlay_system SCRATCH: inside this (private) mount namespace, /etc, /var/lib and
# /usr/local become overlays over the host's, thrown away with SCRATCH; /run/systemd
# is hidden (no systemctl) and /proc/sys read-only: deploy/install then runs as on
# a real host without touching this one.
overlay_system() {
  local scratch="$1" d name
  mount --make-rprivate /
  for d in /etc /var/lib /usr/local; do
    name="${d//\//_}"
    mkdir -p "$scratch/$name/upper" "$scratch/$name/work"
    mount -t overlay overlay -o "lowerdir=$d,upperdir=$scratch/$name/upper,workdir=$scratch/$name/work" "$d"
  done
  if [[ -d /run/systemd ]]; then mount -t tmpfs tmpfs /run/systemd; fi
  mount --bind /proc/sys /proc/sys && mount -o remount,bind,ro /proc/sys
}

# key UNIT KEY: the installed unit file's last value of KEY.
key() {
  local file="/etc/systemd/system/${1/@*./@.}"
  { grep "^$2=" "$file" || true; } | tail -1 | cut -d= -f2-
}

# command_of UNIT: the unit's ExecStart=, specifiers (%S, %i) expanded.
command_of() {
  local instance="${1#*@}"
  instance="${instance%.service}"
  key "$1" ExecStart | sed -e "s|%S|/var/lib|g" -e "s|%i|$instance|g"
}
