"""Small widgets shared by the task panels, sized for FreeCAD's narrow task view."""
from PySide import QtGui


def combo(values, current=None, editable=False):
    """A combo box of values with `current` chosen, that shrinks to the task view's width."""
    box = QtGui.QComboBox()
    box.setEditable(editable)
    box.addItems(list(values))
    box.setSizeAdjustPolicy(QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
    box.setMinimumContentsLength(8)
    if current in values:
        box.setCurrentIndex(list(values).index(current))
    return box
