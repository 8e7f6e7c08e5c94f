#!/usr/bin/env python3
"""Tests of deploy/: the systemd units, the installer and the installed configs.

  deploy_test.py units   --build BUILD [--deploy DIR]   systemd-analyze verify / security, unit policy
  deploy_test.py install --build BUILD [--deploy DIR]   deploy/install into scratch roots: trees, modes,
                                                         idempotence, configs kept, uninstall, purge
  deploy_test.py configs --build BUILD [--deploy DIR]   every unit's command line and configs accepted
                                                         by the real programs; the roles' configs agree

--deploy picks another deploy/ tree (a copy with a planted fault shows that a case fails).
Everything happens under a scratch directory; nothing is installed on this host, systemctl
and sysctl are never run (a PATH shim records any call and the cases assert there was none).
Needs root (ownership, an image root's user database); exits 77 (skipped) otherwise.
"""
import argparse
import hashlib
import os
import re
import shutil
import stat
import subprocess
import sys
import tarfile
import tempfile
import tomllib
from pathlib import Path

SOURCE = Path(__file__).resolve().parents[2]
FAILURES = []


def check(cond, what):
    if cond:
        print(f"ok    {what}")
    else:
        print(f"FAIL  {what}")
        FAILURES.append(what)
    return cond


# ----------------------------------------------------------------- expected trees, by hand
PROGRAMS = ["ddpgfd", "ddpgfd-actor", "ddpgfd-driver", "ddpgfd-learner", "ddpgfd-lcm-spy", "ddpgfd-mirror",
            "ddpgfd-replay", "ddpgfd-safety"]
MODELS = sorted(p.name for p in (SOURCE / "sim/models").glob("*.xml"))  # sim/'s install rule: every MJCF


def expected_files(roles, prefix="/usr/local", credentials_from_learner=True):
    """Files (not directories) a bare staging root holds after deploy/install --role ROLES."""
    p = prefix.lstrip("/")
    files = {f"{p}/bin/{b}" for b in PROGRAMS}
    files |= {f"{p}/share/java/ddpgfd_lcmtypes.jar", f"{p}/share/ddpgfd/install-manifest",
              f"{p}/share/ddpgfd/cyclonedds/loopback.xml", f"{p}/share/doc/ddpgfd/OPERATIONS.md",
              f"{p}/share/doc/ddpgfd/SAFETY.md", f"{p}/lib/sysusers.d/ddpgfd.conf",
              "etc/sysctl.d/90-ddpgfd.conf", "etc/systemd/system/ddpgfd-training.target"}
    files |= {f"{p}/share/ddpgfd/models/{m}" for m in MODELS}
    configs = ["common.toml", "cyclonedds.xml"]
    units = []
    if "learner" in roles:
        configs += ["replay.toml", "learner.toml", "evaluator.toml", "mirror.toml"]
        units += ["ddpgfd-replay.service", "ddpgfd-learner.service", "ddpgfd-evaluator.service",
                  "ddpgfd-mirror.service"]
        if credentials_from_learner:
            files |= {f"etc/ddpgfd/dds-security/{f}" for f in
                      ["ca.pem", "ca.key", "governance.xml", "governance.p7s", "permissions.xml", "permissions.p7s"]}
            files |= {f"etc/ddpgfd/dds-security/{r}/{f}" for r in
                      ["replay", "learner", "actor", "evaluator", "mirror", "tools"] for f in ["cert.pem", "key.pem"]}
    if "actors" in roles:
        configs += ["actor.toml"]
        units += ["ddpgfd-actor@.service"]
    if "robot" in roles:
        configs += ["driver.toml", "safety.toml", "robot-actor.toml"]
        units += ["ddpgfd-driver.service", "ddpgfd-safety.service", "ddpgfd-robot-actor.service",
                  "ddpgfd-robot.target"]
        files.add("etc/ddpgfd/robot.keys")
    files |= {f"etc/ddpgfd/{c}" for c in configs}
    files |= {f"{p}/share/ddpgfd/etc/{c}" for c in configs + ["90-ddpgfd.conf"]}
    files |= {f"etc/systemd/system/{u}" for u in units}
    return files


IMAGE_FILES = {"etc/passwd", "etc/group", "etc/passwd-", "etc/group-", "etc/shadow", "etc/gshadow", "etc/.pwd.lock"}


def tree_files(root):
    out = set()
    for dirpath, _, names in os.walk(root):
        for n in names:
            out.add(os.path.relpath(os.path.join(dirpath, n), root))
    return out


def snapshot(root):
    """Every path's type, mode, owner, size, mtime and content hash."""
    snap = {}
    for dirpath, dirs, names in os.walk(root):
        for n in dirs + names:
            full = os.path.join(dirpath, n)
            st = os.lstat(full)
            digest = ""
            if stat.S_ISREG(st.st_mode):
                digest = hashlib.sha256(Path(full).read_bytes()).hexdigest()
            elif stat.S_ISLNK(st.st_mode):
                digest = os.readlink(full)
            snap[os.path.relpath(full, root)] = (stat.S_IFMT(st.st_mode), stat.S_IMODE(st.st_mode), st.st_uid,
                                                 st.st_gid, st.st_size, st.st_mtime_ns, digest)
    return snap


def diff_snapshots(a, b):
    lines = []
    for k in sorted(set(a) | set(b)):
        if a.get(k) != b.get(k):
            lines.append(f"{k}: {a.get(k)} -> {b.get(k)}")
    return lines


class Env:
    """A scratch directory, PATH shims for systemctl/sysctl that record calls, the installer."""

    def __init__(self, args):
        self.build = Path(args.build).resolve()
        self.deploy = Path(args.deploy).resolve() if args.deploy else SOURCE / "deploy"
        self.tmp = Path(tempfile.mkdtemp(prefix="ddpgfd-deploy-test-"))
        self.shims = self.tmp / "shims"
        self.shims.mkdir()
        self.calls = self.tmp / "forbidden-calls"
        for tool in ["systemctl", "sysctl"]:
            shim = self.shims / tool
            shim.write_text(f"#!/bin/sh\necho \"{tool} $*\" >> {self.calls}\nexit 0\n")
            shim.chmod(0o755)

    def freeze_build(self):
        """A build tree of the test's own whose install rules copy a snapshot of the real one's
        installed files: runs compared for idempotence then see the same programs even while
        the real tree is rebuilt meanwhile (cmake --install leaves unchanged files alone, so a
        rebuilt program would be a change)."""
        stage = self.tmp / "frozen-stage"
        r = subprocess.run(["cmake", "--install", str(self.build), "--prefix", "/usr/local"], capture_output=True,
                           text=True, env=dict(os.environ, DESTDIR=str(stage)))
        if r.returncode != 0:
            raise RuntimeError(f"cmake --install {self.build}: {r.stdout}{r.stderr}")
        frozen = self.tmp / "frozen-build"
        frozen.mkdir()
        rules = []
        for f in sorted((stage / "usr/local").rglob("*")):
            if f.is_file():
                kind = "PROGRAM" if os.access(f, os.X_OK) else "FILE"
                rel = f.parent.relative_to(stage / "usr/local")
                rules.append(f'file(INSTALL DESTINATION "${{CMAKE_INSTALL_PREFIX}}/{rel}" TYPE {kind} FILES "{f}")')
        (frozen / "cmake_install.cmake").write_text("\n".join(rules) + "\n")
        self.build = frozen

    def install(self, destdir, *args, installer=None, expect=0, user=None):
        cmd = [str(installer or self.deploy / "install"), "--build-dir", str(self.build)]
        if destdir is not None:
            cmd += ["--destdir", str(destdir)]
        cmd += list(args)
        if user is not None:
            cmd = ["setpriv", f"--reuid={user}", f"--regid={user}", "--clear-groups", "--"] + cmd
        env = dict(os.environ, PATH=f"{self.shims}:{os.environ['PATH']}")
        env.pop("DESTDIR", None)
        r = subprocess.run(cmd, capture_output=True, text=True, env=env)
        if r.returncode != expect:
            print(f"  $ {' '.join(cmd)}\n  exit {r.returncode} (expected {expect})\n{r.stdout}{r.stderr}")
        return r

    def image_root(self, name):
        """A root with a user database, as an image being built would have."""
        root = self.tmp / name
        (root / "etc").mkdir(parents=True)
        (root / "etc/passwd").write_text("root:x:0:0:root:/root:/bin/bash\n")
        (root / "etc/group").write_text("root:x:0:\n")
        return root

    def forbidden_calls(self):
        return self.calls.read_text() if self.calls.exists() else ""

    def done(self, keep=False):
        if not keep:
            shutil.rmtree(self.tmp, ignore_errors=True)


def read_unit(path):
    """[section] -> key -> list of values (systemd allows repeated keys)."""
    sections, cur = {}, None
    for line in Path(path).read_text().splitlines():
        line = line.strip()
        if not line or line[0] in "#;":
            continue
        if line.startswith("["):
            cur = sections.setdefault(line.strip("[]"), {})
            continue
        k, _, v = line.partition("=")
        cur.setdefault(k.strip(), []).append(v.strip())
    return sections


def one(unit, section, key):
    vals = unit.get(section, {}).get(key, [])
    return vals[-1] if vals else None


SERVICES = {  # unit -> (its config files after common.toml, Restart=, real-time)
    "ddpgfd-replay.service": (["replay.toml"], "on-failure", False),
    "ddpgfd-learner.service": (["learner.toml"], "on-failure", False),
    "ddpgfd-actor@.service": (["actor.toml"], "on-failure", False),
    "ddpgfd-evaluator.service": (["evaluator.toml"], "on-failure", False),
    "ddpgfd-mirror.service": (["mirror.toml"], "on-failure", False),
    "ddpgfd-driver.service": (["driver.toml"], "no", True),
    "ddpgfd-safety.service": (["safety.toml"], "no", True),
    "ddpgfd-robot-actor.service": (["robot-actor.toml"], "no", False),
}
TARGETS = ["ddpgfd-training.target", "ddpgfd-robot.target"]
# Services whose program sends no READY=1 / WATCHDOG=1 yet (units_run_test checks the others do).
NOT_NOTIFYING = set()


def instance_name(unit):
    return unit.replace("@.", "@7.")


# ----------------------------------------------------------------- units
def test_units(env):
    if not check(shutil.which("systemd-analyze") is not None, "systemd-analyze is installed (Debian: systemd)"):
        return
    dest = env.tmp / "all"
    r = env.install(dest, "--role", "all")
    if not check(r.returncode == 0, "deploy/install --role all into a scratch root"):
        return
    # systemd-analyze --root needs the units every unit leans on (sysinit.target, ...): the host's.
    vroot = env.tmp / "vroot"
    shutil.copytree(dest, vroot, symlinks=True)
    host_units = Path("/lib/systemd/system")
    shutil.copytree(host_units, vroot / "lib/systemd/system", symlinks=True,
                    ignore=shutil.ignore_patterns("ddpgfd-*"))

    def verify(root, name):
        return subprocess.run(["systemd-analyze", "verify", f"--root={root}", "--man=no", "--generators=no", name],
                              capture_output=True, text=True, cwd=env.tmp)

    names = [instance_name(u) for u in SERVICES] + TARGETS
    for name in names:
        r = verify(vroot, name)
        out = (r.stdout + r.stderr).strip()
        check(r.returncode == 0 and not out, f"systemd-analyze verify {name}" + (f": {out}" if out else ""))

    # The check can fail: a unit with an unknown key, and one whose program is missing.
    broken = env.tmp / "vroot-broken"
    shutil.copytree(vroot, broken, symlinks=True)
    unit = broken / "etc/systemd/system/ddpgfd-replay.service"
    unit.write_text(unit.read_text().replace("WatchdogSec=", "WatchdogSecs="))
    (broken / "usr/local/bin/ddpgfd-safety").unlink()
    r1, r2 = verify(broken, "ddpgfd-replay.service"), verify(broken, "ddpgfd-safety.service")
    check("Unknown key" in r1.stdout + r1.stderr, "verify reports a planted unknown key")
    check(r2.returncode != 0 and "not executable" in r2.stdout + r2.stderr, "verify reports a missing program")

    # Hardening, as systemd scores it (0 = locked down, 10 = exposed; --threshold in tenths).
    for u in SERVICES:
        name = instance_name(u)
        r = subprocess.run(["systemd-analyze", "security", "--offline=yes", f"--root={vroot}", "--threshold=20",
                            "--no-pager", name], capture_output=True, text=True, cwd=env.tmp)
        level = re.search(r"Overall exposure level for \S+: ([0-9.]+)", r.stdout + r.stderr)
        check(r.returncode == 0 and level is not None and float(level.group(1)) <= 2.0,
              f"{name}: systemd-analyze security exposure "
                                 f"{level.group(1) if level else '?'} <= 2.0")

    # Policy: what each unit must say.
    sysdir = dest / "etc/systemd/system"
    for u, (configs, restart, realtime) in SERVICES.items():
        unit = read_unit(sysdir / u)
        s = lambda k: one(unit, "Service", k)  # noqa: E731
        if u in NOT_NOTIFYING:
            check(s("Type") == "exec" and s("WatchdogSec") is None,
                  f"{u}: Type=exec, no WatchdogSec (its program does not speak the notify protocol yet)")
        else:
            check(s("Type") == "notify" and s("NotifyAccess") == "main", f"{u}: Type=notify, NotifyAccess=main")
            check(s("WatchdogSec") not in (None, "", "0", "infinity"), f"{u}: WatchdogSec= set ({s('WatchdogSec')})")
        check(s("User") == "ddpgfd" and s("Group") == "ddpgfd" and s("DynamicUser") in (None, "no"),
              f"{u}: runs as the system user ddpgfd (not DynamicUser)")
        check(s("Restart") == restart, f"{u}: Restart={restart} (is {s('Restart')})")
        for key, value in [("ProtectSystem", "strict"), ("ProtectHome", "yes"), ("PrivateTmp", "yes"),
                           ("NoNewPrivileges", "yes"), ("CapabilityBoundingSet", "")]:
            check(s(key) == value, f"{u}: {key}={value}")
        argv = s("ExecStart").split()
        config_args = [argv[i + 1] for i, a in enumerate(argv) if a == "--config"]
        check(config_args == ["/etc/ddpgfd/common.toml"] + [f"/etc/ddpgfd/{c}" for c in configs],
              f"{u}: --config /etc/ddpgfd/common.toml then its role's ({' '.join(config_args)})")
        check(argv[0].startswith("/usr/local/bin/ddpgfd"), f"{u}: ExecStart names an installed program")
        for flag in ["--data_dir", "--checkpoint_dir", "--policy_out", "--summary_out"]:
            if flag in argv:
                value = argv[argv.index(flag) + 1]
                state = s("StateDirectory")
                check(state is not None and value.startswith(f"%S/{state}"),
                      f"{u}: {flag} {value} lies in its StateDirectory={state}")
        if realtime:
            check(s("LimitMEMLOCK") == "infinity", f"{u}: LimitMEMLOCK=infinity")
            check(s("RestrictRealtime") in (None, "no"), f"{u}: no RestrictRealtime (its loop is SCHED_FIFO)")
            check(s("LimitRTPRIO") is not None and 0 < int(s("LimitRTPRIO")) < 99, f"{u}: LimitRTPRIO in 1..98")
            check(s("CPUSchedulingPolicy") is None, f"{u}: no CPUSchedulingPolicy (the program raises its threads)")
        else:
            check(s("RestrictRealtime") == "yes", f"{u}: RestrictRealtime=yes")
        if u == "ddpgfd-safety.service":
            check(s("CPUAffinity") not in (None, ""), "ddpgfd-safety.service: CPUAffinity= set")
        if u == "ddpgfd-actor@.service":
            check("--actor_id" in argv and argv[argv.index("--actor_id") + 1] == "%i",
                  "ddpgfd-actor@.service: --actor_id %i")
        robot = u in ("ddpgfd-driver.service", "ddpgfd-safety.service", "ddpgfd-robot-actor.service")
        part_of = one(unit, "Unit", "PartOf")
        check(part_of == ("ddpgfd-robot.target" if robot else "ddpgfd-training.target"), f"{u}: PartOf={part_of}")
        wanted = one(unit, "Install", "WantedBy")
        check((wanted is None) if robot else (wanted == "ddpgfd-training.target"),
              f"{u}: " + ("no [Install]: never started at boot" if robot else "WantedBy=ddpgfd-training.target"))
    robot_target = read_unit(sysdir / "ddpgfd-robot.target")
    check(robot_target.get("Install") is None, "ddpgfd-robot.target: no [Install] (an operator starts the robot)")
    wants = " ".join(robot_target["Unit"].get("Wants", [])).split()
    check(sorted(wants) == ["ddpgfd-driver.service", "ddpgfd-robot-actor.service", "ddpgfd-safety.service"],
          "ddpgfd-robot.target wants the driver, the gate and the robot actor")
    safety = read_unit(sysdir / "ddpgfd-safety.service")
    check("ddpgfd-driver.service" in " ".join(safety["Unit"].get("After", [])), "the gate starts after the driver")
    check(env.forbidden_calls() == "", f"no systemctl/sysctl call under DESTDIR ({env.forbidden_calls().strip()})")


# ----------------------------------------------------------------- install
def test_install(env):
    # The real build tree's install rules give exactly the expected files.
    r = env.install(env.tmp / "real-build", "--role", "all")
    got, want = tree_files(env.tmp / "real-build"), expected_files(["learner", "actors", "robot"])
    check(r.returncode == 0 and got == want, f"--role all from {env.build}: the expected tree"
          + "".join(f"\n      missing {f}" for f in sorted(want - got))
          + "".join(f"\n      extra   {f}" for f in sorted(got - want)))
    env.freeze_build()
    # Each role alone, and all of them, into bare staging roots: exactly the expected files.
    for roles in (["learner"], ["actors"], ["robot"], ["learner", "actors", "robot"]):
        dest = env.tmp / ("bare-" + "-".join(roles))
        r = env.install(dest, "--role", ",".join(roles))
        if not check(r.returncode == 0, f"--role {','.join(roles)}: exit 0"):
            continue
        got, want = tree_files(dest), expected_files(roles)
        check(got == want, f"--role {','.join(roles)}: the expected tree"
              + "".join(f"\n      missing {f}" for f in sorted(want - got))
              + "".join(f"\n      extra   {f}" for f in sorted(got - want)))
        check("user ddpgfd: not created" in r.stdout, f"--role {','.join(roles)}: a bare root gets no user, a note")
        for d in ["var/lib/ddpgfd"] + (["var/lib/ddpgfd/inputs"] if "learner" in roles else []):
            check((dest / d).is_dir(), f"--role {','.join(roles)}: {d}/ exists")
        before = snapshot(dest)
        r = env.install(dest, "--role", ",".join(roles))
        changed = diff_snapshots(before, snapshot(dest))
        check(r.returncode == 0 and not changed and "up to date" in r.stdout,
              f"--role {','.join(roles)}: a second run changes nothing" + "".join(f"\n      {c}" for c in changed))
        units = list((dest / "etc/systemd/system").glob("ddpgfd-*"))
        check(all("/usr/local/bin/" in u.read_text() or u.suffix == ".target" for u in units),
              f"--role {','.join(roles)}: units name /usr/local/bin")

    # An image root (it has a user database): the user is made, secrets belong to it.
    img = env.image_root("image")
    r = env.install(img, "--role", "learner,robot")
    check(r.returncode == 0, "image root --role learner,robot: exit 0")
    passwd = (img / "etc/passwd").read_text()
    m = re.search(r"^ddpgfd:x:(\d+):(\d+):[^:]*:/var/lib/ddpgfd:/usr/sbin/nologin$", passwd, re.M)
    if check(m is not None, "the system user ddpgfd is in the image's passwd (home /var/lib/ddpgfd, no login)"):
        uid, gid = int(m.group(1)), int(m.group(2))
        check(uid < 1000, f"ddpgfd is a system user (uid {uid})")
        keys = os.stat(img / "etc/ddpgfd/robot.keys")
        check(stat.S_IMODE(keys.st_mode) == 0o600 and (keys.st_uid, keys.st_gid) == (uid, gid),
              f"robot.keys: mode 0600, owner ddpgfd (is {stat.S_IMODE(keys.st_mode):o}, {keys.st_uid}:{keys.st_gid})")
        text = (img / "etc/ddpgfd/robot.keys").read_text()
        check(all(re.search(rf"^{role} [0-9a-f]{{64}}$", text, re.M) for role in
                  ["driver", "safety", "actor", "operator"]), "robot.keys holds a key per robot-bus role")
        sec = img / "etc/ddpgfd/dds-security"
        st = os.stat(sec)
        check(stat.S_IMODE(st.st_mode) == 0o700 and st.st_uid == uid, "dds-security/: 0700, owner ddpgfd")
        for role in ["replay", "learner", "evaluator", "mirror"]:
            st = os.stat(sec / role / "key.pem")
            check(stat.S_IMODE(st.st_mode) == 0o600 and st.st_uid == uid, f"dds-security/{role}/key.pem: 0600, ddpgfd")
        st = os.stat(sec / "ca.key")
        check(stat.S_IMODE(st.st_mode) == 0o600 and st.st_uid == 0, "dds-security/ca.key: 0600, root's (not ddpgfd's)")
        st = os.stat(img / "etc/ddpgfd/common.toml")
        check(st.st_uid == 0 and stat.S_IMODE(st.st_mode) == 0o644, "configs: root's, 0644")
        before = snapshot(img)
        r = env.install(img, "--role", "learner,robot")
        changed = diff_snapshots(before, snapshot(img))
        check(r.returncode == 0 and not changed, "image root: a second run changes nothing (user, owners, keys)"
              + "".join(f"\n      {c}" for c in changed))
        # Another host's credentials: only the roles it runs, never the CA's key.
        bundle = env.tmp / "creds.tar.gz"
        with tarfile.open(bundle, "w:gz") as t:
            for name in ["ca.pem", "ca.key", "governance.p7s", "permissions.p7s", "actor", "learner"]:
                t.add(sec / name, arcname=name)
        actor_host = env.image_root("actor-host")
        r = env.install(actor_host, "--role", "actors", "--credentials", str(bundle))
        got = {str(p.relative_to(actor_host / "etc/ddpgfd/dds-security"))
               for p in (actor_host / "etc/ddpgfd/dds-security").rglob("*") if p.is_file()}
        check(r.returncode == 0 and got == {"ca.pem", "governance.p7s", "permissions.p7s", "actor/cert.pem",
                                            "actor/key.pem"},
              f"--credentials: an actor host gets the CA certificate, the signed documents and actor/ only ({sorted(got)})")
        st = os.stat(actor_host / "etc/ddpgfd/dds-security/actor/key.pem")
        check(stat.S_IMODE(st.st_mode) == 0o600 and st.st_uid != 0, "--credentials: actor/key.pem 0600, ddpgfd's")
        r = env.install(env.tmp / "no-creds", "--role", "actors")
        check(r.returncode == 0 and not (env.tmp / "no-creds/etc/ddpgfd/dds-security").exists()
              and "copy it from the learning host" in r.stdout,
              "an actor host without --credentials makes no CA of its own and says where they come from")
        r = env.install(env.tmp / "bad-creds", "--role", "robot", "--credentials", str(sec / "replay"), expect=2)
        check(r.returncode == 2, "--credentials without ca.pem / actor/: exit 2")

    # Configs: an edited one is kept; a new shipped version goes beside it; an unedited one is updated.
    dest = env.tmp / "bare-learner-actors-robot"
    actor_toml = dest / "etc/ddpgfd/actor.toml"
    actor_toml.write_text(actor_toml.read_text() + "noise = 0.2   # this host's\n")
    edited = actor_toml.read_text()
    before = snapshot(dest)
    r = env.install(dest, "--role", "all")
    changed = diff_snapshots(before, snapshot(dest))
    check(r.returncode == 0 and not changed, "an edited config, nothing new shipped: nothing changes, no .dist"
          + "".join(f"\n      {c}" for c in changed))
    newer = env.tmp / "newer"                       # the next version of deploy/ (and docs/ beside it)
    shutil.copytree(env.deploy, newer / "deploy")
    shutil.copytree(SOURCE / "docs", newer / "docs")
    for name in ["actor.toml", "common.toml"]:
        f = newer / "deploy/config" / name
        f.write_text(f.read_text() + "# a newer version\n")
    r = env.install(dest, "--role", "all", installer=newer / "deploy/install")
    check(r.returncode == 0 and actor_toml.read_text() == edited, "the edited actor.toml is kept")
    dist = dest / "etc/ddpgfd/actor.toml.dist"
    check(dist.exists() and dist.read_text() == (newer / "deploy/config/actor.toml").read_text()
          and "actor.toml.dist" in r.stdout, "the new actor.toml is beside it as actor.toml.dist, and said so")
    check((dest / "etc/ddpgfd/common.toml").read_text() == (newer / "deploy/config/common.toml").read_text(),
          "the unedited common.toml is updated to the new version")
    before = snapshot(dest)
    r = env.install(dest, "--role", "all", installer=newer / "deploy/install")
    changed = diff_snapshots(before, snapshot(dest))
    check(not changed, "with a .dist beside an edited config, a rerun changes nothing"
          + "".join(f"\n      {c}" for c in changed))
    actor_toml.write_text(dist.read_text())          # the operator merged
    env.install(dest, "--role", "all", installer=newer / "deploy/install")
    check(not dist.exists(), "once the config equals the shipped one, the .dist goes")

    # Another prefix: programs there, ExecStart= says so.
    opt = env.tmp / "opt"
    r = env.install(opt, "--role", "learner", "--prefix", "/opt/ddpgfd")
    got = tree_files(opt)
    check(r.returncode == 0 and got == expected_files(["learner"], prefix="/opt/ddpgfd"),
          "--prefix /opt/ddpgfd: the expected tree" + "".join(f"\n      {f}" for f in sorted(
              got ^ expected_files(["learner"], prefix="/opt/ddpgfd"))))
    text = (opt / "etc/systemd/system/ddpgfd-replay.service").read_text()
    check("ExecStart=/opt/ddpgfd/bin/ddpgfd-replay " in text and "/usr/local" not in text,
          "--prefix /opt/ddpgfd: ExecStart=/opt/ddpgfd/bin/ddpgfd-replay")

    # Uninstall: units, programs and shared files go; /etc/ddpgfd and /var/lib/ddpgfd stay.
    state = dest / "var/lib/ddpgfd/replay/transitions.lcmlog"
    state.parent.mkdir(parents=True)
    state.write_bytes(b"acknowledged batches")
    wants = dest / "etc/systemd/system/ddpgfd-training.target.wants"
    wants.mkdir()
    (wants / "ddpgfd-actor@3.service").symlink_to("../ddpgfd-actor@.service")   # systemctl enable made it
    kept = {f: h for f, h in snapshot(dest).items() if f.startswith(("etc/ddpgfd", "var/lib/ddpgfd"))}
    r = env.install(dest, "--uninstall")
    left = tree_files(dest)
    check(r.returncode == 0 and all(f.startswith(("etc/ddpgfd/", "var/lib/ddpgfd/")) for f in left),
          "--uninstall removes every unit, program and shared file"
          + "".join(f"\n      left {f}" for f in sorted(left) if not f.startswith(("etc/ddpgfd/", "var/lib/ddpgfd/"))))
    check({f: h for f, h in snapshot(dest).items() if f.startswith(("etc/ddpgfd", "var/lib/ddpgfd"))} == kept,
          "--uninstall keeps /etc/ddpgfd (configs, keys, credentials) and /var/lib/ddpgfd (state) as they were")
    check(not wants.exists(), "--uninstall removes the enablement links")
    r = env.install(dest, "--uninstall", "--purge")
    check(r.returncode == 0 and tree_files(dest) == set(), "--uninstall --purge leaves no file")
    # An edited sysctl file stays.
    img2 = env.tmp / "sysctl"
    env.install(img2, "--role", "actors")
    (img2 / "etc/sysctl.d/90-ddpgfd.conf").write_text("net.core.rmem_max = 16777216\n")
    env.install(img2, "--uninstall")
    check((img2 / "etc/sysctl.d/90-ddpgfd.conf").exists(), "--uninstall keeps an edited /etc/sysctl.d/90-ddpgfd.conf")

    # Refusals.
    check(env.install(env.tmp / "x", expect=2).returncode == 2, "no --role: exit 2")
    check(env.install(env.tmp / "x", "--role", "gpu", expect=2).returncode == 2, "an unknown role: exit 2")
    r = env.install(None, "--role", "actors", user=65534, expect=2)
    check(r.returncode == 2 and "needs root" in r.stderr, "installing into / as a user: exit 2, needs root")
    check(env.forbidden_calls() == "", f"no systemctl/sysctl call under DESTDIR ({env.forbidden_calls().strip()})")


# ----------------------------------------------------------------- configs
def test_configs(env):
    dest = env.tmp / "all"
    r = env.install(dest, "--role", "all")
    if not check(r.returncode == 0, "deploy/install --role all into a scratch root"):
        return
    etc = dest / "etc/ddpgfd"
    state = env.tmp / "state"
    state.mkdir()

    def probe(argv):
        """Runs the program on the command line with its configs; stops at a bad log level, which is
        checked after every config file and flag has been applied."""
        return subprocess.run(argv + ["--log_level", "not-a-level"], capture_output=True, text=True, timeout=60)

    def unit_argv(unit):
        line = one(read_unit(dest / "etc/systemd/system" / unit), "Service", "ExecStart")
        line = line.replace("%i", "7").replace("%S", str(state))
        return [a.replace("/etc/ddpgfd/", f"{etc}/").replace("/usr/local/", f"{dest}/usr/local/")
                for a in line.split()]

    for unit in SERVICES:
        argv = unit_argv(unit)
        r = probe(argv)
        out = r.stdout + r.stderr
        check(r.returncode == 2 and "not-a-level" in out and "config" not in out.replace("not-a-level", ""),
              f"{unit}: {os.path.basename(argv[0])} takes its command line and configs"
              + ("" if r.returncode == 2 and "not-a-level" in out else f": {out.strip()[-400:]}"))
    # The probe can fail: a key no program knows, in a copy of a role's file.
    bad = env.tmp / "bad.toml"
    bad.write_text((etc / "actor.toml").read_text() + "actorid = 3\n")
    argv = unit_argv("ddpgfd-actor@.service")
    argv[argv.index(f"{etc}/actor.toml")] = str(bad)
    r = probe(argv)
    check(r.returncode == 2 and "unknown key 'actorid'" in r.stderr, "the probe catches an unknown key")

    # What the roles must agree on.
    cfg = {n: tomllib.loads((etc / f"{n}.toml").read_text()) for n in
           ["common", "replay", "learner", "actor", "evaluator", "mirror", "driver", "safety", "robot-actor"]}
    producers = ["actor", "evaluator", "robot-actor"]
    for key in ["task", "reward", "n_step", "gamma"]:
        values = {n: cfg[n].get(key) for n in ["replay"] + producers}
        check(len(set(values.values())) == 1 and None not in values.values(), f"{key} agrees: {values}")
    check(cfg["learner"]["learner"]["gamma"] == cfg["replay"]["gamma"], "learner.gamma is the replay server's gamma")
    check(cfg["driver"]["twin"]["task"] == cfg["robot-actor"]["task"], "the twin's scene is the robot actor's task")
    ids = {"evaluator": cfg["evaluator"]["actor_id"], "robot-actor": cfg["robot-actor"]["actor_id"]}
    check(cfg["robot-actor"]["actor_id"] in cfg["safety"]["safety"]["actor_ids"],
          "the robot actor's id is in the gate's allow-list")
    check(len(set(ids.values())) == 2 and all(i >= 100 for i in ids.values()),
          f"the evaluator and the robot actor have ids of their own, clear of ddpgfd-actor@0..99 ({ids})")
    keys = {cfg["driver"]["driver"]["key_file"], cfg["safety"]["safety"]["key_file"],
            cfg["robot-actor"]["robot"]["key_file"]}
    check(keys == {"/etc/ddpgfd/robot.keys"} and (etc / "robot.keys").exists(),
          "driver, gate and robot actor name the key file the installer made")
    bus = cfg["common"]["bus"]
    check(bus["dds_security"] == "/etc/ddpgfd/dds-security" and (etc / "dds-security/ca.pem").exists(),
          "bus.dds_security names the credentials the installer made")
    check(bus["dds_config"] == "file:///etc/ddpgfd/cyclonedds.xml" and (etc / "cyclonedds.xml").exists(),
          "bus.dds_config names the installed Cyclone XML")
    check("ttl=0" in bus["lcm_robot_url"], "the robot bus stays on the robot host (ttl=0)")
    check("ttl=1" in bus["lcm_training_url"], "the training telemetry reaches the other hosts (ttl=1)")
    check(bus["dds_domain_id"] != 0, "the stack's DDS domain is not 0 (Cyclone's and ROS 2's default)")
    for n in ["driver", "safety"]:
        check(cfg[n]["bus"]["dds_security"] == "off", f"{n}.toml: no DDS role (it speaks the robot bus only)")
    for n in ["replay", "learner"]:
        paths = cfg[n].get("demos", []) + ([cfg[n]["normalizer"]] if "normalizer" in cfg[n] else [])
        check(all(p.startswith("/var/lib/ddpgfd/inputs/") for p in paths) and (dest / "var/lib/ddpgfd/inputs").is_dir(),
              f"{n}.toml: its inputs lie in /var/lib/ddpgfd/inputs, which the installer makes")
    for unit, section in [("ddpgfd-safety.service", "safety"), ("ddpgfd-driver.service", "driver")]:
        limit = int(one(read_unit(dest / "etc/systemd/system" / unit), "Service", "LimitRTPRIO"))
        prio = cfg[section][section]
        check(prio["rt_priority"] <= limit and prio["io_priority"] < prio["rt_priority"] and prio["require_realtime"],
              f"{unit}: LimitRTPRIO={limit} covers {section}.rt_priority {prio['rt_priority']}; require_realtime")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case", choices=["units", "install", "configs"])
    ap.add_argument("--build", required=True)
    ap.add_argument("--deploy", help="the deploy/ tree to test (default: the source tree's)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch directory")
    args = ap.parse_args()
    if os.geteuid() != 0:
        print("deploy_test: needs root (file ownership, an image root's user database); skipped")
        return 77
    env = Env(args)
    try:
        {"units": test_units, "install": test_install, "configs": test_configs}[args.case](env)
    finally:
        env.done(keep=args.keep or bool(FAILURES))
        if FAILURES:
            print(f"scratch kept: {env.tmp}")
    print(f"{len(FAILURES)} failure(s)" if FAILURES else "all passed")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
