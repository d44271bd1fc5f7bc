;;;; Trajectories: lists of tool-frame poses in :map.
;;;;
;;;; The thesis moves the gripper along a list of poses (§3.2.3, §3.3.2).
;;;; After a contact it shifts the whole list against the classified offset
;;;; ("adjust_trajectory_against_offset", listing 5 line 23) and re-spaces it
;;;; randomly so that the next push hits with a different strength
;;;; ("recalculate_trajectory", line 26).  The spiral search of industrial
;;;; peg-in-hole is a list of lateral offsets.

(in-package #:assembly.plans)

(defun %check-trajectory (trajectory)
  (unless (and (consp trajectory) (every #'pose-p trajectory))
    (error 'invalid-argument :name 'trajectory :value trajectory
                             :expected "a non-empty list of poses")))

(defun %lerp-pose (a b s)
  (make-pose (v+ (origin a) (v* (v- (origin b) (origin a)) s))
             (slerp (orientation a) (orientation b) s)))

(defun make-linear-trajectory (start goal &key (step 0.01d0) count)
  "A list of poses from the pose START to the pose GOAL inclusive, positions
interpolated linearly and orientations by slerp.  Either COUNT poses (at
least 2) or as many as make consecutive poses at most STEP metres apart.
Signals INVALID-ARGUMENT for a non-positive STEP or a COUNT below 2."
  (check-type start pose)
  (check-type goal pose)
  (let* ((distance (v-dist (origin start) (origin goal)))
         (n (cond (count
                   (unless (and (integerp count) (>= count 2))
                     (error 'invalid-argument :name 'count :value count
                                              :expected "an integer >= 2"))
                   count)
                  (t (let ((step (check-finite step 'step 'make-linear-trajectory)))
                       (unless (plusp step)
                         (error 'invalid-argument :name 'step :value step
                                                  :expected "a positive distance"))
                       (max 2 (1+ (ceiling (- (/ distance step) 1d-9)))))))))
    (loop for i from 0 below n
          collect (%lerp-pose start goal (/ i (float (1- n) 1d0))))))

(defun trajectory-goal (trajectory)
  "The last pose of TRAJECTORY."
  (car (last trajectory)))

(defun shift-trajectory (trajectory dx dy &optional (dz 0d0))
  "TRAJECTORY with every pose translated by (DX DY DZ) in the world frame:
the thesis' whole-trajectory adjustment.  Returns a fresh list."
  (%check-trajectory trajectory)
  (let ((dx (check-finite dx 'dx)) (dy (check-finite dy 'dy))
        (dz (check-finite dz 'dz)))
    (mapcar (lambda (p) (translate-pose p :x dx :y dy :z dz)) trajectory)))

(defun offset-class-vector (class)
  "The unit world-frame direction (as two values DX DY) in which the offset
class CLASS (:+X-OFF :-X-OFF :+Y-OFF :-Y-OFF) says the gripper is off."
  (ecase class
    (:+x-off (values 1d0 0d0))
    (:-x-off (values -1d0 0d0))
    (:+y-off (values 0d0 1d0))
    (:-y-off (values 0d0 -1d0))))

(defun adjust-trajectory-against-offset (trajectory class step)
  "Shift TRAJECTORY by STEP metres against the offset class CLASS: for
:+X-OFF (gripper too far along +x) every pose moves by -STEP along x."
  (multiple-value-bind (dx dy) (offset-class-vector class)
    (let ((step (check-finite step 'step)))
      (shift-trajectory trajectory (- (* dx step)) (- (* dy step))))))

(defun respace-trajectory (trajectory &key from (random-state *random-state*)
                                           (min-factor 0.5d0) (max-factor 1.5d0)
                                           count)
  "A re-spaced copy of TRAJECTORY (the thesis' recalculate_trajectory): it
starts at the pose FROM (default: TRAJECTORY's first pose), ends at
TRAJECTORY's last pose, and has COUNT poses (default: as many as before)
whose gaps are drawn uniformly between MIN-FACTOR and MAX-FACTOR of the even
gap, from RANDOM-STATE.  Denser or wider poses make the next push hit with a
different strength.  Returns a fresh list; the first and last poses are
exactly FROM and the goal."
  (%check-trajectory trajectory)
  (let* ((start (or from (first trajectory)))
         (goal (trajectory-goal trajectory))
         (n (max 2 (or count (length trajectory))))
         (gaps (loop repeat (1- n)
                     collect (+ min-factor (random (max 1d-12 (- max-factor min-factor))
                                                   random-state))))
         (total (reduce #'+ gaps))
         (acc 0d0))
    (check-type start pose)
    (append (list start)
            (loop for (g . rest) on gaps
                  do (incf acc g)
                  collect (if rest (%lerp-pose start goal (/ acc total)) goal)))))

(defun spiral-offsets (&key (pitch 0.002d0) (spacing 0.001d0) (max-radius 0.03d0))
  "Lateral offsets (a list of (DX . DY) conses, metres) along an Archimedean
spiral r = PITCH · θ / 2π from the centre outwards, consecutive points about
SPACING apart along the arc, up to MAX-RADIUS: the search pattern of the
force-controlled spiral search used as industrial baseline.  The first
offset is (0 . 0)."
  (let ((pitch (check-finite pitch 'pitch)) (spacing (check-finite spacing 'spacing))
        (max-radius (check-finite max-radius 'max-radius)))
    (unless (and (plusp pitch) (plusp spacing) (plusp max-radius))
      (error 'invalid-argument :name 'spiral :value (list pitch spacing max-radius)
                               :expected "positive pitch, spacing and radius"))
    (let ((b (/ pitch (* 2 pi))) (theta 0d0) (points (list (cons 0d0 0d0))))
      (loop
        ;; arc length element ds = sqrt(r^2 + b^2) dθ
        (let* ((r (* b theta))
               (dtheta (/ spacing (sqrt (+ (* r r) (* b b))))))
          (incf theta dtheta)
          (let ((r (* b theta)))
            (when (> r max-radius) (return (nreverse points)))
            (push (cons (* r (cos theta)) (* r (sin theta))) points)))))))
