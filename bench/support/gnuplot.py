"""Figures through gnuplot (scripts/setup installs gnuplot-nox), shared by the benchmark scripts.

Figures(out, who): data(name, rows) writes a whitespace-separated data file under out/plot/ (None
as '?', gnuplot's missing value) and returns its path; run(png, terminal, lines) runs a script
(kept as out/plot/NAME.gp) that draws out/PNG. Without gnuplot it says so once and draws nothing.
"""
import os
import shutil
import subprocess
import sys


def gp_quote(s):
    return "'" + str(s).replace("'", "''") + "'"


class Figures:
    def __init__(self, out, who):
        self.out, self.who, self.written = out, who, []
        self.plot_dir = os.path.join(out, "plot")
        self.gnuplot = shutil.which("gnuplot")
        if not self.gnuplot:
            print(f"{who}: no gnuplot (scripts/setup installs gnuplot-nox): no figures", file=sys.stderr)

    def data(self, name, rows):
        os.makedirs(self.plot_dir, exist_ok=True)
        path = os.path.join(self.plot_dir, name)
        with open(path, "w") as f:
            for r in rows:
                f.write(" ".join("?" if v is None else str(v) for v in r) + "\n")
        return path

    def run(self, png, terminal, lines):
        if not self.gnuplot:
            return
        path = os.path.join(self.out, png)
        script = [f"set terminal pngcairo {terminal}", f"set output {gp_quote(path)}", "set datafile missing '?'",
                  "set grid", "set key noenhanced", "set title noenhanced"] + lines
        os.makedirs(self.plot_dir, exist_ok=True)
        with open(os.path.join(self.plot_dir, png.replace(".png", ".gp")), "w") as f:
            f.write("\n".join(script) + "\n")
        r = subprocess.run([self.gnuplot], input="\n".join(script) + "\n", text=True, capture_output=True,
                           check=False)
        if r.returncode != 0 or not os.path.exists(path):
            print(f"{self.who}: gnuplot failed for {png}: {r.stderr.strip()[-500:]}", file=sys.stderr)
        else:
            self.written.append(png)
