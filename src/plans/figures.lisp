;;;; Figures with gnuplot: each writer leaves NAME.dat (the numbers),
;;;; NAME.gp (the script) and NAME.png in a directory, so a figure can be
;;;; re-plotted or re-styled without re-running an experiment.

(in-package #:assembly.plans)

(define-condition gnuplot-failed (assembly-error)
  ((script :initarg :script :reader gnuplot-failed-script)
   (output :initarg :output :reader gnuplot-failed-output))
  (:report (lambda (c s) (format s "gnuplot failed on ~A: ~A" (gnuplot-failed-script c)
                                 (gnuplot-failed-output c))))
  (:documentation "gnuplot is missing or rejected a figure script."))

(defvar *gnuplot* "gnuplot" "The gnuplot executable.")

(defun %figure-paths (directory name)
  (let ((dir (uiop:ensure-directory-pathname directory)))
    (ensure-directories-exist dir)
    (values (merge-pathnames (format nil "~A.dat" name) dir)
            (merge-pathnames (format nil "~A.gp" name) dir)
            (merge-pathnames (format nil "~A.png" name) dir))))

(defun %write-lines (path lines)
  (with-open-file (o path :direction :output :if-exists :supersede)
    (dolist (l lines) (write-line l o))))

(defun run-gnuplot (script)
  "Run gnuplot on the file SCRIPT in SCRIPT's directory (the scripts name
their data and output files relative to it).  Signals GNUPLOT-FAILED on a
non-zero exit."
  (multiple-value-bind (out err code)
      (uiop:run-program (list *gnuplot* (file-namestring script))
                        :directory (uiop:pathname-directory-pathname script)
                        :output :string :error-output :string :ignore-error-status t)
    (unless (and code (zerop code))
      (error 'gnuplot-failed :script script :output (concatenate 'string out err)))
    script))

(defun %fmt (x) (format nil "~,6F" x))

(defun plot-offsets-by-pushes (trials directory &key (name "fig-4-3-offsets-by-pushes")
                                                     (title "Target offsets and pushes (cf. thesis Fig. 4.3)")
                                                     (units "m"))
  "Fig. 4.3: each trial's target offset (plist :DX :DY) drawn as a point
whose size grows with its :PUSHES; failures (:SUCCESS NIL) as crosses.
Writes NAME.dat/.gp/.png under DIRECTORY; returns the PNG path."
  (multiple-value-bind (dat gp png) (%figure-paths directory name)
    (%write-lines dat (cons "# dx dy pushes success"
                            (mapcar (lambda (tr)
                                      (format nil "~A ~A ~D ~D" (%fmt (getf tr :dx)) (%fmt (getf tr :dy))
                                              (getf tr :pushes 0) (if (getf tr :success) 1 0)))
                                    trials)))
    (%write-lines gp
                  (list "set terminal png size 800,800"
                        (format nil "set output '~A'" (file-namestring png))
                        (format nil "set title '~A'" title)
                        (format nil "set xlabel 'x offset (~A)'; set ylabel 'y offset (~A)'" units units)
                        "set size square; set grid"
                        (format nil "plot '~A' using 1:2:(0.5+sqrt($3)/2):($4>0?$3:1/0) with points pt 7 ps variable palette title 'success (size, colour: pushes)', \\"
                                (file-namestring dat))
                        (format nil "     '~A' using ($4>0?1/0:$1):2 with points pt 2 ps 2 lc rgb 'red' title 'failure'"
                                (file-namestring dat))))
    (run-gnuplot gp)
    png))

(defun plot-adjustment-path (path target directory &key (name "fig-4-4-adjustment-path")
                                                         (title "One adjustment path (cf. thesis Fig. 4.4)"))
  "Fig. 4.4: the gripper's corrections PATH (a list of (UX . UY), first
first, starting from (0 . 0)) towards the needed correction TARGET (a
cons).  Returns the PNG path."
  (multiple-value-bind (dat gp png) (%figure-paths directory name)
    (%write-lines dat (append (list "# step ux uy")
                              (loop for (ux . uy) in (cons '(0d0 . 0d0) path) for i from 0
                                    collect (format nil "~D ~A ~A" i (%fmt ux) (%fmt uy)))))
    (%write-lines gp
                  (list "set terminal png size 800,800"
                        (format nil "set output '~A'" (file-namestring png))
                        (format nil "set title '~A'" title)
                        "set xlabel 'x correction (m)'; set ylabel 'y correction (m)'; set size square; set grid"
                        (format nil "set label 1 'goal' at ~A,~A point pt 3 ps 3 lc rgb 'red' offset 1,1"
                                (%fmt (car target)) (%fmt (cdr target)))
                        (format nil "plot '~A' using 2:3 with linespoints pt 7 title 'correction after each contact', \\"
                                (file-namestring dat))
                        (format nil "     '' using 2:3:1 with labels offset 1,1 notitle")))
    (run-gnuplot gp)
    png))

(defun plot-confusion-matrix (matrix directory &key (name "fig-4-5-confusion")
                                                    (title "Confusion matrix (cf. thesis Fig. 4.5)")
                                                    (classes (append +offset-classes+ '(:none))))
  "Fig. 4.5: MATRIX, a list of rows (true class → counts per predicted class,
in the order CLASSES), as a heat map with the counts printed.  Returns the
PNG path."
  (multiple-value-bind (dat gp png) (%figure-paths directory name)
    (%write-lines dat (cons "# true predicted count"
                            (loop for row in matrix for i from 0
                                  append (loop for n in row for j from 0
                                               collect (format nil "~D ~D ~D" j i n)))))
    (let ((labels (format nil "(~{'~(~A~)' ~D~^, ~})"
                          (loop for c in classes for i from 0 append (list c i)))))
      (%write-lines gp
                    (list "set terminal png size 700,600"
                          (format nil "set output '~A'" (file-namestring png))
                          (format nil "set title '~A'" title)
                          (format nil "set xtics ~A; set ytics ~A" labels labels)
                          "set xlabel 'classified'; set ylabel 'actual offset'"
                          (format nil "set xrange [-0.5:~,1F]; set yrange [~,1F:-0.5]"
                                  (- (length classes) 0.5) (- (length classes) 0.5))
                          "set palette defined (0 'white', 1 'steelblue'); unset key"
                          (format nil "plot '~A' using 1:2:3 with image, '' using 1:2:(sprintf('%d',$3)) with labels"
                                  (file-namestring dat)))))
    (run-gnuplot gp)
    png))

(defun plot-force-traces (traces directory &key (name "appendix-a-force-traces")
                                                (title "Averaged contact wrench per offset (cf. thesis App. A)"))
  "Appendix A: TRACES, a plist offset-label → list of samples (time fx fy fz
tx ty tz) already averaged over contacts, one panel per offset with forces
(N) and torques (N·m × 100).  Returns the PNG path."
  (multiple-value-bind (dat gp png) (%figure-paths directory name)
    (let ((labels (loop for (label) on traces by #'cddr collect label)))
      (%write-lines dat
                    (loop for (label samples) on traces by #'cddr
                          append (append (list (format nil "# ~(~A~): t fx fy fz tx ty tz" label))
                                         (mapcar (lambda (s) (format nil "~{~,6F~^ ~}" s)) samples)
                                         (list "" ""))))
      (%write-lines gp
                    (append
                     (list (format nil "set terminal png size 1000,~D" (* 260 (max 1 (ceiling (length labels) 2))))
                           (format nil "set output '~A'" (file-namestring png))
                           (format nil "set multiplot layout ~D,2 title '~A'"
                                   (max 1 (ceiling (length labels) 2)) title)
                           "set grid; set xlabel 'time since contact (s)'")
                     (loop for label in labels for i from 0
                           collect (format nil "set title '~(~A~)'; plot '~A' index ~D using 1:2 w l t 'Fx', '' index ~D using 1:3 w l t 'Fy', '' index ~D using 1:4 w l t 'Fz', '' index ~D using 1:($5*100) w l t 'Tx x100', '' index ~D using 1:($6*100) w l t 'Ty x100'"
                                           label (file-namestring dat) i i i i i))
                     (list "unset multiplot"))))
    (run-gnuplot gp)
    png))

(defun plot-touch-residuals (results methods directory &key (name "table-4-3-touch-residuals")
                                                            (title "Belief - truth after touching (cf. thesis Table 4.3)"))
  "Table 4.3 as a figure: each touch trial's residual (plist :ERROR-X-MM
:ERROR-Y-MM, with :METHOD) as a point, one colour per method of METHODS,
with the ±0.5 mm target square; the untouched offsets are left out (they
are 20–30 mm).  Returns the PNG path."
  (multiple-value-bind (dat gp png) (%figure-paths directory name)
    (let ((shown (remove :none methods)))
      (%write-lines dat
                    (loop for m in shown
                          append (append (list (format nil "# ~(~A~): x_mm y_mm" m))
                                         (loop for r in results
                                               when (eq (getf r :method) m)
                                                 collect (format nil "~,4F ~,4F" (getf r :error-x-mm)
                                                                 (getf r :error-y-mm)))
                                         (list "" ""))))
      (%write-lines gp
                    (list "set terminal png size 800,800"
                          (format nil "set output '~A'" (file-namestring png))
                          (format nil "set title '~A'" title)
                          "set xlabel 'x residual (mm)'; set ylabel 'y residual (mm)'; set size square; set grid"
                          "set object 1 rect from -0.5,-0.5 to 0.5,0.5 fs empty border lc rgb 'red'"
                          (format nil "plot ~{~A~^, ~}"
                                  (loop for m in shown for i from 0
                                        collect (format nil "'~A' index ~D using 1:2 with points pt 7 ps 0.8 title '~(~A~)'"
                                                        (file-namestring dat) i m))))))
    (run-gnuplot gp)
    png))
