;;;; scripts/bench sim [--json FILE] [--sensor ideal|realistic|both] [--seconds S]
;;;; Simulated seconds per wall second while pushing in contact, and the
;;;; wrench rate actually delivered, for the bare fingertips and for a held
;;;; part (the :realistic preset then holds it on its slipping grasp joint).
;;;; The headline sim_speed_factor is the slowest of the runs.  Also: how far
;;;; a push overshoots the first touch when a PURSUE watcher stops it at 3 N,
;;;; with and without the watcher's fluent as the motion's guard.

(quiet-load "assembly/sim")

(in-package #:assembly.sim)

(defun %bench-push (preset held seconds)
  "Push along a table top in contact for about SECONDS of simulated time;
return a plist of the figures."
  (let* ((down (tf:axis-angle->quaternion (tf:make-3d-vector 1 0 0) pi))
         ;; the bare fingertips end at the tool origin; a held 4 cm cube
         ;; reaches 2 cm further
         (contact-z (if held 0.08d0 0.06d0))
         (scene (append (list (list :name :table :type :box :shape '(:box 0.4 0.4 0.2)
                                    :pose (tf:make-pose (tf:make-3d-vector 0.5d0 0 -0.04d0)
                                                        (tf:make-identity-rotation))))
                        (when held
                          (list (list :name :part :type :box :shape '(:box 0.04 0.04 0.04)
                                      :pose (tf:make-pose (tf:make-3d-vector 0.5d0 0.25d0 0.2d0)
                                                          (tf:make-identity-rotation)))))))
         (at (lambda (x y z) (tf:make-pose (tf:make-3d-vector x y z) down))))
    (with-sim (s :sensor preset :seed 1 :scene scene
                 :gripper-pose (funcall at 0.5d0 (if held 0.25d0 0d0) (if held 0.2d0 0.1d0)))
      (when held
        (sim-grasp s :part)
        (sim-move-gripper s (list (funcall at 0.5d0 0d0 0.1d0))))
      ;; into contact (3 mm past the first touch), then push along the surface
      (sim-move-gripper s (list (funcall at 0.5d0 0 (- contact-z 0.003d0))))
      (let* ((frames0 (sensor-model-frames (sim-sensor s)))
             (steps0 (sim-steps s))
             (sim0 (sim-time s))
             (wall0 (assembly.core:monotonic-seconds))
             (dist (* 0.05d0 seconds 0.5d0)))
        (sim-move-gripper s (list (funcall at (+ 0.5d0 dist) 0 (- contact-z 0.003d0))
                                  (funcall at 0.5d0 0 (- contact-z 0.003d0)))
                          :motion :pushing :watch-sensor t)
        (let* ((wall (- (assembly.core:monotonic-seconds) wall0))
               (simulated (- (sim-time s) sim0))
               (frames (- (sensor-model-frames (sim-sensor s)) frames0)))
          (list :sensor preset :held (if held "part" "fingertips")
                :simulated_s simulated :wall_s wall
                :sim_speed_factor (/ simulated wall)
                :wrench_rate_hz (/ frames simulated)
                :step_us (/ (* 1d6 wall) (max 1 (- (sim-steps s) steps0)))
                :physics_hz (/ 1d0 (sim-physics-dt s))))))))

(defun %bench-preempt (preset guarded)
  "Overshoot (mm past the hanging hand's first touch) of a push into a table
stopped by a PURSUE watcher (aggregate force > 3 N), with or without the
watcher's fluent as the motion's guard."
  (let ((down (tf:axis-angle->quaternion (tf:make-3d-vector 1 0 0) pi)))
    (with-sim-robot (r :sensor preset :belief nil :wrench-fluent (fl:make-fluent :name :bench)
                       :scene (list (list :name :table :type :box :shape '(:box 0.2 0.2 0.2)
                                          :pose (tf:make-pose (tf:make-3d-vector 0.5d0 0 -0.04d0)
                                                              (tf:make-identity-rotation))))
                       :gripper-pose (tf:make-pose (tf:make-3d-vector 0.5d0 0 0.1d0) down))
      (platform:zero-wrench-sensor r)
      (let* ((s (sim-robot-sim r))
             (touch (+ 0.06d0 (- (tf:z (tf:origin (measured-tool-pose s)))
                                 (tf:z (tf:origin (actual-hand-tool-pose s))))))
             (contact (fl:fl> (fl:fl-funcall #'platform:aggregate-force
                                             (sim-robot-wrench-fluent r))
                              3d0))
             (motion (desig:make-designator
                      :motion `((:type :pushing)
                                (:poses (,(tf:make-pose (tf:make-3d-vector 0.5d0 0 -0.1d0) down)))
                                ,@(when guarded `((:guard ,contact)))))))
        (assembly.language:pursue (fl:wait-for contact) (desig:perform motion))
        (* 1000 (- touch (tf:z (tf:origin (measured-tool-pose s)))))))))

(let* ((options (assembly.core:parse-command-line
                 (assembly.core:script-args)
                 '((:json :string nil) (:sensor ("ideal" "realistic" "both") :both)
                   (:seconds :real 5d0))))
       (presets (if (eq (getf options :sensor) :both)
                    '(:ideal :realistic)
                    (list (getf options :sensor))))
       (runs (loop for preset in presets
                   append (loop for held in '(nil t)
                                collect (%bench-push preset held (getf options :seconds)))))
       (preempt '())
       (slowest (reduce (lambda (a b) (if (< (getf a :sim_speed_factor) (getf b :sim_speed_factor)) a b))
                        runs)))
  (format t "~&~10A ~11A ~12A ~8A ~17A ~15A ~8A~%" "sensor" "held" "simulated s" "wall s"
          "sim_speed_factor" "wrench_rate_hz" "step µs")
  (dolist (r runs)
    (format t "~10A ~11A ~12,3F ~8,3F ~17,1F ~15,1F ~8,2F~%" (string-downcase (getf r :sensor))
            (getf r :held) (getf r :simulated_s) (getf r :wall_s) (getf r :sim_speed_factor)
            (getf r :wrench_rate_hz) (getf r :step_us)))
  (format t "slowest run: ~,1F simulated s per wall s~%" (getf slowest :sim_speed_factor))
  (setf preempt
        (loop for preset in presets
              append (loop for guarded in '(nil t)
                           collect (let ((mm (sort (loop repeat 10 collect (%bench-preempt preset guarded))
                                                   #'<)))
                                     (list :sensor preset :guard (if guarded "yes" "no")
                                           :overshoot_mm_median (nth 5 mm)
                                           :overshoot_mm_max (car (last mm)))))))
  (format t "~&~%push stopped by a pursue watcher at 3 N (10 runs each; mm past the first touch)~%")
  (format t "~10A ~6A ~10A ~10A~%" "sensor" "guard" "median" "max")
  (dolist (p preempt)
    (format t "~10A ~6A ~10,2F ~10,2F~%" (string-downcase (getf p :sensor)) (getf p :guard)
            (getf p :overshoot_mm_median) (getf p :overshoot_mm_max)))
  (when (getf options :json)
    (assembly.core:write-json-file (getf options :json)
                                   (list :sim_speed_factor (getf slowest :sim_speed_factor)
                                         :wrench_rate_hz (getf slowest :wrench_rate_hz)
                                         :slowest_run (format nil "~(~A~) ~A" (getf slowest :sensor)
                                                              (getf slowest :held))
                                         :physics_hz (getf slowest :physics_hz)
                                         :runs runs :preemption preempt))))
