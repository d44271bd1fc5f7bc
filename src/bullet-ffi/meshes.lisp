;;;; Mesh loading (STL, OBJ) — in progress.
(in-package #:assembly.bullet)
