;;;; scripts/bench sim [--json FILE] [--sensor ideal|realistic] [--seconds S]
;;;; Simulated seconds per wall second while pushing in contact, and the
;;;; wrench rate actually delivered.

(quiet-load "assembly/sim")

(in-package #:assembly.sim)

(let* ((options (assembly.core:parse-command-line
                 (assembly.core:script-args)
                 '((:json :string nil) (:sensor ("ideal" "realistic") :realistic)
                   (:seconds :real 5d0))))
       (down (tf:axis-angle->quaternion (tf:make-3d-vector 1 0 0) pi))
       (results '()))
  (dolist (preset (list (getf options :sensor)))
    (with-sim (s :sensor preset :seed 1
                 :scene (list (list :name :table :type :box :shape '(:box 0.2 0.2 0.2)
                                    :pose (tf:make-pose (tf:make-3d-vector 0.5d0 0 -0.04d0)
                                                        (tf:make-identity-rotation))))
                 :gripper-pose (tf:make-pose (tf:make-3d-vector 0.5d0 0 0.07d0) down))
      ;; into contact, then push along the surface for SECONDS of simulated time
      (sim-move-gripper s (list (tf:make-pose (tf:make-3d-vector 0.5d0 0 0.057d0) down)))
      (let* ((frames0 (sensor-model-frames (sim-sensor s)))
             (sim0 (sim-time s))
             (wall0 (assembly.core:monotonic-seconds))
             (dist (* 0.05d0 (getf options :seconds) 0.5d0)))
        (sim-move-gripper s (list (tf:make-pose (tf:make-3d-vector (+ 0.5d0 dist) 0 0.057d0) down)
                                  (tf:make-pose (tf:make-3d-vector 0.5d0 0 0.057d0) down))
                          :motion :pushing :watch-sensor t)
        (let* ((wall (- (assembly.core:monotonic-seconds) wall0))
               (simulated (- (sim-time s) sim0))
               (frames (- (sensor-model-frames (sim-sensor s)) frames0)))
          (push (list :sensor preset :simulated_s simulated :wall_s wall
                      :sim_speed_factor (/ simulated wall)
                      :wrench_rate_hz (/ frames simulated)
                      :physics_hz (/ 1d0 (sim-physics-dt s)))
                results)))))
  (format t "~&~12A ~12A ~10A ~18A ~16A~%" "sensor" "simulated s" "wall s" "sim_speed_factor"
          "wrench_rate_hz")
  (dolist (r (reverse results))
    (format t "~12A ~12,3F ~10,3F ~18,1F ~16,1F~%" (string-downcase (getf r :sensor))
            (getf r :simulated_s) (getf r :wall_s) (getf r :sim_speed_factor)
            (getf r :wrench_rate_hz)))
  (let ((r (first results)))
    (when (getf options :json)
      (assembly.core:write-json-file (getf options :json)
                                     (list :sim_speed_factor (getf r :sim_speed_factor)
                                           :wrench_rate_hz (getf r :wrench_rate_hz)
                                           :sensor (getf r :sensor)
                                           :simulated_s (getf r :simulated_s)
                                           :wall_s (getf r :wall_s)
                                           :physics_hz (getf r :physics_hz)
                                           :runs (reverse results))))))
