;;;; Finding, building and loading build/libassembly-bullet.so.
;;;;
;;;; The shim is built by `make shim'.  When it is missing or older than its
;;;; sources, loading this layer runs that rule once (under flock, and the
;;;; Makefile writes to a temporary file and renames it, so a process that
;;;; has the old library mapped is never handed a half-written file).

(in-package #:assembly.bullet)

(define-condition shim-unavailable (assembly-error)
  ((path :initarg :path :reader shim-unavailable-path)
   (reason :initarg :reason :reader shim-unavailable-reason))
  (:report (lambda (c s)
             (format s "The Bullet shim ~A cannot be loaded: ~A (run `make shim')"
                     (shim-unavailable-path c) (shim-unavailable-reason c))))
  (:documentation "The C++ shim library is missing, could not be built, or
failed to load."))

(defun %repository-root ()
  (asdf:system-source-directory "assembly/bullet"))

(defun %shim-path ()
  (merge-pathnames "build/libassembly-bullet.so" (%repository-root)))

(defun %shim-stale-p (lib)
  (let ((built (and (probe-file lib) (file-write-date lib))))
    (or (null built)
        (some (lambda (src) (> (file-write-date src) built))
              (append (directory (merge-pathnames "src/bullet-ffi/c/*.cpp" (%repository-root)))
                      (directory (merge-pathnames "src/bullet-ffi/c/*.h" (%repository-root)))
                      (directory (merge-pathnames "src/bullet-ffi/c/*.hpp" (%repository-root))))))))

(defun %build-shim ()
  (let ((root (%repository-root)))
    (ensure-directories-exist (merge-pathnames "build/" root))
    (multiple-value-bind (out err code)
        (uiop:run-program (list "flock" (namestring (merge-pathnames "build/.shim.lock" root))
                                "make" "--no-print-directory" "-C" (namestring root) "shim")
                          :output :string :error-output :string :ignore-error-status t)
      (declare (ignore out))
      (unless (zerop code)
        (error 'shim-unavailable :path (%shim-path)
                                 :reason (format nil "make shim failed: ~A" err))))))

(defvar *shim-loaded* nil "True once the shim library is loaded in this image.")

(defun load-shim (&key (rebuild t))
  "Load the Bullet shim library into this image, building it first with
`make shim' when REBUILD is true and the library is missing or older than
its sources.  Idempotent; called when this layer is loaded.  Signals
SHIM-UNAVAILABLE when the library cannot be built or loaded."
  (unless *shim-loaded*
    (let ((lib (%shim-path)))
      (when (and rebuild (%shim-stale-p lib))
        (%build-shim))
      (unless (probe-file lib)
        (error 'shim-unavailable :path lib :reason "file not found"))
      (handler-case (cffi:load-foreign-library lib)
        (error (e)
          (error 'shim-unavailable :path lib :reason (princ-to-string e))))
      (setf *shim-loaded* t)))
  t)

(load-shim)
