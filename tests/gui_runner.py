"""Run a macro in the real FreeCAD GUI under Xvfb with this repository installed as a Mod."""
import os
import shutil
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def gui_available():
    return shutil.which("freecad") is not None and shutil.which("xvfb-run") is not None


def run_gui_macro(macro, out_dir, env_extra, timeout=240):
    """Returns FreeCAD's combined output; the macro writes its results into out_dir."""
    home = os.path.join(out_dir, "home")
    for mod in (".FreeCAD/Mod", ".local/share/FreeCAD/Mod"):   # FreeCAD 0.20, 1.x
        os.makedirs(os.path.join(home, mod), exist_ok=True)
        link = os.path.join(home, mod, "WireWorkbench")
        if not os.path.lexists(link):
            os.symlink(ROOT, link)
    env = dict(os.environ, HOME=home, QTWEBENGINE_CHROMIUM_FLAGS="--no-sandbox",
               WIREWB_GUI_OUT=out_dir, **env_extra)
    env.pop("DISPLAY", None)
    proc = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1280x900x24", "freecad",
                           os.path.join(ROOT, "tests", "gui", macro)],
                          env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          timeout=timeout, cwd=out_dir)
    return proc.returncode, proc.stdout.decode("utf-8", "replace")
