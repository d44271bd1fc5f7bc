;;;; Named scenes for the sim node and the ROS tests: the true world the sim
;;;; node simulates, and the erroneous belief a plan process starts from
;;;; (the same specs with the seeded errors applied, as the embedded
;;;; simulated robot builds it).

(in-package #:assembly.ros)

(defparameter *sim-node-scenes*
  (list
   :touch-block
   (list :scene (list (list :name :block :type :block :shape '(:box 0.06d0 0.06d0 0.06d0)
                            :pose (make-pose (make-3d-vector 0.55d0 0d0 0.03d0)
                                             (make-identity-rotation))))
         ;; the belief has the block 1 cm too far along -x
         :errors '(:object-offsets ((:block -0.01d0 0d0 0d0)))))
  "Scene name (keyword) → plist (:SCENE object specs :ERRORS plist of
MAKE-SCENE-ERRORS keys).")

(defun scene-definition (name)
  "The (:SCENE … :ERRORS …) plist of the scene NAME (a keyword or string).
Signals INVALID-ARGUMENT for an unknown scene."
  (let* ((key (if (stringp name) (intern (string-upcase name) :keyword) name))
         (def (getf *sim-node-scenes* key)))
    (or def (error 'invalid-argument :name 'scene :value name
                                     :expected (format nil "one of ~{~(~A~)~^, ~}"
                                                       (loop for (k nil) on *sim-node-scenes*
                                                             by #'cddr collect k))))))

(defun make-scene-robot (name &rest args)
  "A simulated robot (ASSEMBLY.SIM:MAKE-SIM-ROBOT) in the true world of the
scene NAME, paced to real time unless ARGS give another :REAL-TIME-FACTOR
(it drives a ROS node), without a belief of its own.  ARGS go to
MAKE-SIM-ROBOT and take precedence."
  (let ((def (scene-definition name)))
    ;; Called by name: the sim layer's robot wrapper may load after this file
    ;; was written against it.
    (apply #'uiop:symbol-call :assembly.sim :make-sim-robot
           (append args (list :scene (getf def :scene) :errors (getf def :errors)
                              :belief nil :real-time-factor 1d0)))))

(defun make-scene-belief (name &key (seed 0))
  "A fresh belief state holding the objects of the scene NAME where the
robot believes them (true poses with the scene's errors).  The caller owns
it (ASSEMBLY.BELIEF:DESTROY-BELIEF-STATE)."
  (let* ((def (scene-definition name))
         (specs (getf def :scene))
         (errors (apply #'assembly.sim:make-scene-errors specs :seed seed (getf def :errors)))
         (belief (assembly.belief:make-belief-state :name name)))
    (dolist (spec specs belief)
      (assembly.belief:add-object (getf spec :name) (or (getf spec :type) :object)
                                  (getf spec :shape)
                                  (assembly.sim:believed-pose errors (getf spec :name)
                                                              (getf spec :pose))
                                  :holder (getf spec :holder) :belief belief))))
