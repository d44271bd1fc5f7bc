;;;; Malformed mesh files under tests/data/meshes/ and a word the MESH-ERROR
;;;; reason must contain.  Used by tests/bullet.lisp (meshes.malformed-files).
(("empty.stl" "empty")
 ("empty.obj" "no usable triangles")
 ("binary-truncated.stl" "truncated")
 ("binary-too-short.stl" "too short")
 ("ascii-no-endsolid.stl" "truncated")
 ("ascii-bad-number.stl" "not a number")
 ("ascii-two-vertices.stl" "3 vertices")
 ("obj-index-out-of-range.obj" "out of range")
 ("obj-degenerate.obj" "degenerate")
 ("binary-nan.stl" "non-finite")
 ("does-not-exist.stl" "no such file")
 ("cube-ascii.ply" "unknown mesh type"))
