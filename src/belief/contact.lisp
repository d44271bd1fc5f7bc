;;;; Contact-point estimation for a touch (thesis §3.3.1–3.3.2).
;;;;
;;;; Both estimators answer: if the moving object (the held part, or a
;;;; fingertip shape at a pose) travels along DIRECTION, where does it first
;;;; touch TARGET?  They search the window of travel [-RETRACT, RANGE-RETRACT]
;;;; (3 cm back, 6 cm in all, as the thesis) and return
;;;;   (values CONTACT-POINT TRAVEL QUERIES)
;;;; CONTACT-POINT is on the target's surface in :map, TRAVEL the signed
;;;; distance along DIRECTION from the moving object's current pose to the
;;;; pose of first contact (what the touch plan corrects by), QUERIES how many
;;;; Bullet collision queries were made.  Nothing in the window:
;;;; OFFSET-TOO-BIG.
;;;;
;;;; (a) PSEUDO-RAYCAST-CONTACT-POINT is the thesis' listing 9: copy the world,
;;;;     retract 3 cm, step 1 mm, and stop at the first step where Bullet
;;;;     reports any manifold point.  It inherits Bullet's collision margins
;;;;     and contact-breaking threshold: contact is reported before the true
;;;;     surfaces meet, a bias of about a millimetre, plus up to one step.
;;;; (b) EXACT-CONTACT-POINT measures the nominal (margin-free) surfaces with
;;;;     GJK and advances conservatively: for each pair of convex pieces the
;;;;     distance d(t) along the ray is convex in t, so the Newton step
;;;;     t + d/(closing speed) never passes the first contact and converges in
;;;;     a handful of queries (one for faces square to the direction).

(in-package #:assembly.belief)

(defparameter *contact-retract* 0.03d0
  "Metres the estimators start behind the moving object's pose (thesis: 3 cm).")
(defparameter *contact-range* 0.06d0
  "Length of the search window in metres (thesis: 6 cm).")
(defparameter *contact-step* 0.001d0
  "Step of the pseudo ray cast in metres (thesis: 1 mm).")
(defparameter *exact-max-iterations* 60
  "Most distance queries EXACT-CONTACT-POINT spends on one pair of pieces.")

(defun %direction (direction)
  "DIRECTION (a non-zero 3d-vector or one of :+x :-x :+y :-y :+z :-z) as a
unit 3d-vector."
  (let ((v (case direction
             (:+x (tf:make-3d-vector 1 0 0)) (:-x (tf:make-3d-vector -1 0 0))
             (:+y (tf:make-3d-vector 0 1 0)) (:-y (tf:make-3d-vector 0 -1 0))
             (:+z (tf:make-3d-vector 0 0 1)) (:-z (tf:make-3d-vector 0 0 -1))
             (t direction))))
    (unless (typep v 'tf:3d-vector)
      (error 'invalid-argument :name 'direction :value direction
                               :expected "a 3d-vector or :+x :-x :+y :-y :+z :-z"))
    (let ((n (tf:v-norm v)))
      (unless (> n 1d-12)
        (error 'invalid-argument :name 'direction :value direction
                                 :expected "a non-zero vector"))
      (tf:v* v (/ 1d0 n)))))

(defun %window (retract range)
  (let ((retract (%finite-real retract 'retract 'contact-estimation))
        (range (%finite-real range 'range 'contact-estimation)))
    (unless (and (>= retract 0d0) (> range 0d0))
      (error 'invalid-argument :name 'range :value (list retract range)
                               :expected "RETRACT >= 0 and RANGE > 0"))
    (values (- retract) (- range retract))))

(defun %moving (belief moving pose)
  "The moving object's shape description and pose: MOVING names an object of
BELIEF (POSE, if given, overrides its pose) or is a shape description at POSE."
  (cond ((keywordp moving)
         (let ((o (%object belief moving)))
           (values (obj-shape o) (if pose (%check-pose pose) (obj-pose o)))))
        (t (unless pose
             (error 'invalid-argument :name 'pose :value nil
                                      :expected "the pose of the moving shape"))
           (values (check-shape-spec moving) (%check-pose pose)))))

(defun %shift (pose u s)
  (tf:make-pose (tf:v+ (tf:origin pose) (tf:v* u s)) (tf:orientation pose)))

;;; (a) the thesis' pseudo ray cast.

(defun pseudo-raycast-contact-point (moving target direction
                                     &key pose (belief *belief*)
                                       (retract *contact-retract*) (range *contact-range*)
                                       (step *contact-step*))
  "The thesis' estimate (§3.3.1, listing 9) of where MOVING first touches
TARGET when it travels along DIRECTION.  MOVING is an object name of BELIEF
(at its believed pose, or at POSE) or a shape description (a fingertip) at
POSE; TARGET names an object; DIRECTION is a 3d-vector or :+x :-x :+y :-y.
Copies BELIEF, moves MOVING back by RETRACT (3 cm) and forward in STEPs of
1 mm over RANGE (6 cm) until Bullet reports any contact point between the two.
Returns (values CONTACT-POINT-ON-TARGET TRAVEL QUERIES); signals
OFFSET-TOO-BIG when no step touches.  BELIEF itself is not changed."
  (let ((u (%direction direction))
        (step (%finite-real step 'step 'pseudo-raycast-contact-point)))
    (unless (> step 0d0)
      (error 'invalid-argument :name 'step :value step :expected "a positive step"))
    (multiple-value-bind (t0 t1) (%window retract range)
      (with-belief-lock (belief)
        (%object belief target)
        (multiple-value-bind (shape start) (%moving belief moving pose)
          (let ((copy (copy-world :belief belief :name "pseudo ray cast")))
            (unwind-protect
                 (let* ((mname (if (keywordp moving) moving
                                   (loop for i from 0
                                         for n = (intern (format nil "%PROBE-~D" i) :keyword)
                                         unless (gethash n (%belief-objects copy)) return n)))
                        (mobj (if (keywordp moving)
                                  (%object copy moving)
                                  (progn (add-object mname :probe shape start :belief copy)
                                         (%object copy mname))))
                        (tobj (%object copy target))
                        (world (%belief-world copy))
                        (steps (max 1 (round (- t1 t0) step))))
                   (dotimes (k steps)
                     (let ((travel (+ t0 (* k step))))
                       (%place copy mobj (%shift start u travel))
                       (let ((points (%contact-points world (obj-body mobj) (obj-body tobj))))
                         (when points
                           (let ((p (reduce (lambda (a b) (if (<= (cp-distance a) (cp-distance b)) a b))
                                            points)))
                             (return-from pseudo-raycast-contact-point
                               (values (cp-point-b p) travel (1+ k))))))))
                   (error 'offset-too-big :moving moving :target target
                                          :direction direction :reason :no-contact))
              (destroy-belief-state copy))))))))

;;; (b) exact contact points.

(defstruct (piece (:constructor make-piece (shape local center half)))
  shape      ; Bullet convex shape
  local      ; TRANSFORM object frame -> piece frame
  center     ; local AABB centre (3d-vector, piece frame)
  half)      ; local AABB half extents (3d-vector)

(defun %pieces (belief shape)
  "The convex pieces of the shape description SHAPE in BELIEF's world."
  (let ((table (%belief-pieces belief)))
    (or (gethash shape table)
        (setf (gethash shape table)
              (mapcar (lambda (leaf)
                        (multiple-value-bind (lo hi) (%shape-local-aabb (car leaf))
                          (make-piece (car leaf) (cdr leaf)
                                      (tf:v* (tf:v+ lo hi) 0.5d0)
                                      (tf:v* (tf:v- hi lo) 0.5d0))))
                      (%shape-leaves (%world-shape belief shape)))))))

(defstruct (placed (:constructor %make-placed
                       (shape px py pz qx qy qz qw cx cy cz hx hy hz)))
  "A convex piece placed in the world for one estimate: its Bullet SHAPE, its
pose in the world (position PX PY PZ, unit quaternion QX QY QZ QW) and its
world AABB (centre CX CY CZ, half extents HX HY HZ)."
  shape
  (px 0d0 :type double-float) (py 0d0 :type double-float) (pz 0d0 :type double-float)
  (qx 0d0 :type double-float) (qy 0d0 :type double-float) (qz 0d0 :type double-float)
  (qw 1d0 :type double-float)
  (cx 0d0 :type double-float) (cy 0d0 :type double-float) (cz 0d0 :type double-float)
  (hx 0d0 :type double-float) (hy 0d0 :type double-float) (hz 0d0 :type double-float))

(defmacro %rotated ((rx ry rz) (qx qy qz qw) (vx vy vz) &body body)
  "Bind RX RY RZ to the vector (VX VY VZ) rotated by the unit quaternion
(QX QY QZ QW): v + w·t + q×t with t = 2 q×v."
  (let ((tx (gensym "TX")) (ty (gensym "TY")) (tz (gensym "TZ")))
    `(let* ((,tx (* 2d0 (- (* ,qy ,vz) (* ,qz ,vy))))
            (,ty (* 2d0 (- (* ,qz ,vx) (* ,qx ,vz))))
            (,tz (* 2d0 (- (* ,qx ,vy) (* ,qy ,vx))))
            (,rx (+ ,vx (* ,qw ,tx) (- (* ,qy ,tz) (* ,qz ,ty))))
            (,ry (+ ,vy (* ,qw ,ty) (- (* ,qz ,tx) (* ,qx ,tz))))
            (,rz (+ ,vz (* ,qw ,tz) (- (* ,qx ,ty) (* ,qy ,tx)))))
       (declare (double-float ,tx ,ty ,tz ,rx ,ry ,rz))
       ,@body)))

(defun %place-piece (pose piece)
  "PIECE placed by POSE∘local: its world pose and AABB, computed once per
estimate in double-floats (the same composition as TF:TRANSFORM*, whose
rotation is renormalised, without its intermediate objects)."
  (let* ((o (tf:origin pose)) (q (tf:orientation pose))
         (local (piece-local piece))
         (lt (tf:translation local)) (lq (tf:rotation local))
         (c (piece-center piece)) (h (piece-half piece))
         (ax (tf:x q)) (ay (tf:y q)) (az (tf:z q)) (aw (tf:w q))
         (bx (tf:x lq)) (by (tf:y lq)) (bz (tf:z lq)) (bw (tf:w lq)))
    (declare (double-float ax ay az aw bx by bz bw))
    (%rotated (lx ly lz) (ax ay az aw) ((tf:x lt) (tf:y lt) (tf:z lt))
      (let* ((px (+ lx (tf:x o))) (py (+ ly (tf:y o))) (pz (+ lz (tf:z o)))
             (qw (- (* aw bw) (* ax bx) (* ay by) (* az bz)))
             (qx (+ (* aw bx) (* ax bw) (* ay bz) (- (* az by))))
             (qy (+ (* aw by) (- (* ax bz)) (* ay bw) (* az bx)))
             (qz (+ (* aw bz) (* ax by) (- (* ay bx)) (* az bw)))
             (n (sqrt (the (double-float 0d0) (+ (* qx qx) (* qy qy) (* qz qz) (* qw qw))))))
        (declare (double-float px py pz qw qx qy qz n))
        (setf qx (/ qx n) qy (/ qy n) qz (/ qz n) qw (/ qw n))
        (%rotated (cx cy cz) (qx qy qz qw) ((tf:x c) (tf:y c) (tf:z c))
          (let ((hx (tf:x h)) (hy (tf:y h)) (hz (tf:z h)))
            (declare (double-float hx hy hz))
            ;; half extents |R|·h, R the rotation matrix of the unit quaternion
            (%make-placed (piece-shape piece) px py pz qx qy qz qw
                          (+ cx px) (+ cy py) (+ cz pz)
                          (+ (* (abs (- 1d0 (* 2d0 (+ (* qy qy) (* qz qz))))) hx)
                             (* (abs (* 2d0 (- (* qx qy) (* qw qz)))) hy)
                             (* (abs (* 2d0 (+ (* qx qz) (* qw qy)))) hz))
                          (+ (* (abs (* 2d0 (+ (* qx qy) (* qw qz)))) hx)
                             (* (abs (- 1d0 (* 2d0 (+ (* qx qx) (* qz qz))))) hy)
                             (* (abs (* 2d0 (- (* qy qz) (* qw qx)))) hz))
                          (+ (* (abs (* 2d0 (- (* qx qz) (* qw qy)))) hx)
                             (* (abs (* 2d0 (+ (* qy qz) (* qw qx)))) hy)
                             (* (abs (- 1d0 (* 2d0 (+ (* qx qx) (* qy qy))))) hz)))))))))

(defun %swept-overlap-p (m tp u t0 t1)
  "Can the placed piece M, swept along U over travel [T0,T1], touch the
placed piece TP?  (AABB test.)"
  (declare (double-float t0 t1))
  (flet ((axis (mc mh tc th u)
           (declare (double-float mc mh tc th u))
           (let ((lo (- (+ mc (min (* u t0) (* u t1))) mh 1d-6))
                 (hi (+ (+ mc (max (* u t0) (* u t1))) mh 1d-6)))
             (and (<= lo (+ tc th)) (>= hi (- tc th))))))
    (declare (inline axis))
    (and (axis (placed-cx m) (placed-hx m) (placed-cx tp) (placed-hx tp) (tf:x u))
         (axis (placed-cy m) (placed-hy m) (placed-cy tp) (placed-hy tp) (tf:y u))
         (axis (placed-cz m) (placed-hz m) (placed-cz tp) (placed-hz tp) (tf:z u)))))

(defparameter *exact-standoff* 1d-5
  "Distance (metres) EXACT-CONTACT-POINT aims to stop short of contact, so
that GJK is never asked about touching shapes (where it degenerates); the
last few micrometres are taken by a final Newton prediction.")

(defun %placed->buffer (placed ptr)
  "Write the world pose of PLACED as x y z qx qy qz qw at the foreign buffer PTR."
  (setf (cffi:mem-aref ptr :double 0) (placed-px placed)
        (cffi:mem-aref ptr :double 1) (placed-py placed)
        (cffi:mem-aref ptr :double 2) (placed-pz placed)
        (cffi:mem-aref ptr :double 3) (placed-qx placed)
        (cffi:mem-aref ptr :double 4) (placed-qy placed)
        (cffi:mem-aref ptr :double 5) (placed-qz placed)
        (cffi:mem-aref ptr :double 6) (placed-qw placed))
  ptr)

(defun %advance-pair (m tp u t0 tlimit)
  "Conservative advancement of the placed convex pieces M (moving) and TP.  Returns (values STATUS TRAVEL
POINT-ON-TARGET QUERIES), STATUS :HIT, :OVERLAP (at T0) or NIL (no contact
before TLIMIT).  d(t) is convex for a convex pair, so every Newton step
t + d/closing stays at or before the first contact; we aim STANDOFF short
and finish with the Newton prediction once the rest is below 2 STANDOFF.
Both piece poses are written to foreign buffers once; a step only rewrites
the moving piece's position (shifting the object by s·U shifts every piece
by s·U), so the loop conses nothing until it answers."
  (declare (double-float t0 tlimit))
  (let* ((ox (placed-px m)) (oy (placed-py m)) (oz (placed-pz m))
         (ux (tf:x u)) (uy (tf:y u)) (uz (tf:z u))
         (mshape (placed-shape m)) (tshape (placed-shape tp))
         (standoff (float *exact-standoff* 1d0))
         (max-queries *exact-max-iterations*)
         (travel t0)
         (queries 0))
    (declare (double-float ox oy oz ux uy uz standoff travel) (fixnum queries))
    (cffi:with-foreign-objects ((pa :double 7) (pb :double 7) (out :double 10))
      (%placed->buffer tp pb)
      (%placed->buffer m pa)
      (flet ((point-b ()
               (tf:make-3d-vector (cffi:mem-aref out :double 7) (cffi:mem-aref out :double 8)
                                  (cffi:mem-aref out :double 9))))
        (%with-exact-queries (distance mshape tshape)
         (loop
           (when (>= queries max-queries)
             (return (values nil travel nil queries)))
           (setf (cffi:mem-aref pa :double 0) (+ ox (* ux travel))
                 (cffi:mem-aref pa :double 1) (+ oy (* uy travel))
                 (cffi:mem-aref pa :double 2) (+ oz (* uz travel)))
           (distance pa pb out)
           (incf queries)
           (let ((d (cffi:mem-aref out :double 0)))
             (declare (double-float d))
             (cond ((and (= travel t0) (< d -1d-9))
                    (return (values :overlap travel (point-b) queries)))
                   ((<= d 1d-9)
                    (return (values :hit travel (point-b) queries))))
             ;; the normal points from the target towards the moving piece
             (let ((closing (- (+ (* ux (the double-float (cffi:mem-aref out :double 1)))
                                  (* uy (the double-float (cffi:mem-aref out :double 2)))
                                  (* uz (the double-float (cffi:mem-aref out :double 3)))))))
               (declare (double-float closing))
               (when (<= closing 1d-9)
                 (return (values nil travel nil queries)))
               (let ((rest (/ d closing)))
                 (when (> (+ travel rest) tlimit)
                   (return (values nil travel nil queries)))
                 (when (<= rest (* 2 standoff))
                   (return (values :hit (+ travel rest) (point-b) queries)))
                 (incf travel (max (- rest (/ standoff closing)) (* 0.5d0 rest))))))))))))

(defun exact-contact-point (moving target direction
                            &key pose (belief *belief*)
                              (retract *contact-retract*) (range *contact-range*))
  "Where MOVING first touches TARGET when it travels along DIRECTION, on the
true (margin-free) surfaces.  Arguments as for PSEUDO-RAYCAST-CONTACT-POINT;
the same window (RETRACT behind, RANGE long).  Each pair of convex pieces
whose swept bounding boxes meet is advanced with exact GJK distances
(Bullet's margins removed) by conservative Newton steps; the earliest pair
wins.  Returns (values
CONTACT-POINT-ON-TARGET TRAVEL QUERIES).  Signals OFFSET-TOO-BIG with
reason :NO-CONTACT when nothing is hit in the window, :OVERLAPPING-AT-START
when the shapes already overlap at its start.  Changes nothing."
  (let ((u (%direction direction)))
    (multiple-value-bind (t0 t1) (%window retract range)
      (setf t0 (float t0 1d0) t1 (float t1 1d0))
      (with-belief-lock (belief)
        (let ((tobj (%object belief target)))
          (multiple-value-bind (shape mpose) (%moving belief moving pose)
            (let ((tplaced (let ((tpose (obj-pose tobj)))
                             (mapcar (lambda (piece) (%place-piece tpose piece))
                                     (%pieces belief (obj-shape tobj)))))
                  (best nil) (best-point nil) (queries 0))
              (dolist (mpiece (%pieces belief shape))
                (let ((mp (%place-piece mpose mpiece)))
                  (dolist (tp tplaced)
                    (when (%swept-overlap-p mp tp u t0 (or best t1))
                      (multiple-value-bind (status travel point n)
                          (%advance-pair mp tp u t0 (or best t1))
                        (incf queries n)
                        (case status
                          (:overlap
                           (error 'offset-too-big :moving moving :target target
                                                  :direction direction
                                                  :reason :overlapping-at-start))
                          (:hit (when (or (null best) (< travel best))
                                  (setf best travel best-point point)))))))))
              (unless best
                (error 'offset-too-big :moving moving :target target
                                       :direction direction :reason :no-contact))
              (values best-point best queries))))))))
