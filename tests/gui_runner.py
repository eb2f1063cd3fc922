"""Run a macro in the real FreeCAD GUI under Xvfb with this repository installed as a Mod."""
import os
import shutil
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def gui_available():
    return shutil.which("freecad") is not None and shutil.which("xvfb-run") is not None


def install_mod(env):
    """Link this repository into the Mod folder FreeCAD reads for env's HOME (it says which)."""
    mod = subprocess.run(["sh", os.path.join(ROOT, "tools", "freecad-mod-dir.sh")], env=env, check=True,
                         stdout=subprocess.PIPE, timeout=120).stdout.decode().strip()
    os.makedirs(mod, exist_ok=True)
    link = os.path.join(mod, "WireWorkbench")
    if not os.path.lexists(link):
        os.symlink(ROOT, link)


def run_gui_macro(macro, out_dir, env_extra, timeout=240):
    """Returns FreeCAD's exit code and combined output; the macro writes its results into out_dir.

    The output is printed when FreeCAD exits non-zero (pytest shows it with the failure).
    """
    env = dict(os.environ, HOME=os.path.join(out_dir, "home"), QTWEBENGINE_CHROMIUM_FLAGS="--no-sandbox",
               WIREWB_GUI_OUT=out_dir, **env_extra)
    env.pop("DISPLAY", None)
    install_mod(env)
    proc = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1280x900x24", "freecad",
                           os.path.join(ROOT, "tests", "gui", macro)],
                          env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          timeout=timeout, cwd=out_dir)
    log = proc.stdout.decode("utf-8", "replace")
    if proc.returncode != 0:
        print("FreeCAD exited with %d; its output:\n%s" % (proc.returncode, log))
    return proc.returncode, log
