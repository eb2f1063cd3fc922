"""The only layer that converts between FreeCAD shapes and WireWorkbench's plain data."""
