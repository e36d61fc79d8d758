"""Writes tests/data/paraview-*.vtu: a shipped phenotype snapshot re-saved by
VTK's own XML writer (the writer ParaView's "Save Data" uses) in its binary
encodings. Run from the repository root with the `vtk` package from PyPI:

    pip install vtk && python3 tests/data/make-paraview-fixtures.py

The reader test in std-runner/src/vtu.rs checks that each file gives exactly
the mesh of the ASCII original.
"""
import vtk

SOURCE = "data/phenotypes/polar/seed-0.vtu"

reader = vtk.vtkXMLUnstructuredGridReader()
reader.SetFileName(SOURCE)
reader.Update()
grid = reader.GetOutput()

# (file, data mode, encode appended data as base64, compressor, header type, block size)
VARIANTS = [
    # VTK's and ParaView's defaults: appended raw bytes, zlib-compressed
    ("paraview-appended-raw-zlib.vtu", "appended", False, "zlib", 64, None),
    # appended, base64-encoded, zlib in several blocks, 32-bit headers
    ("paraview-appended-base64-zlib.vtu", "appended", True, "zlib", 32, 4096),
    # inline base64 (format="binary"), uncompressed
    ("paraview-binary-inline.vtu", "binary", None, None, 64, None),
]

for name, mode, encode, compressor, header, block in VARIANTS:
    w = vtk.vtkXMLUnstructuredGridWriter()
    w.SetInputData(grid)
    w.SetFileName("tests/data/" + name)
    if mode == "appended":
        w.SetDataModeToAppended()
        w.SetEncodeAppendedData(1 if encode else 0)
    else:
        w.SetDataModeToBinary()
    if compressor == "zlib":
        w.SetCompressorTypeToZLib()
    else:
        w.SetCompressorTypeToNone()
    if header == 64:
        w.SetHeaderTypeToUInt64()
    else:
        w.SetHeaderTypeToUInt32()
    if block:
        w.SetBlockSize(block)
    if w.Write() != 1:
        raise SystemExit("cannot write " + name)
    print("wrote tests/data/" + name)
