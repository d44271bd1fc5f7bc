;;;; Contact-point estimation benchmark: the thesis' pseudo ray cast (a)
;;;; against the exact margin-free method (b) over random cases with
;;;; analytic truth (boxes, tilted boxes, hulls, tilted targets, concave
;;;; compounds; each along +x +y -x -y).
;;;;   scripts/bench contact [--cases N] [--seed S] [--json FILE]

(unless (find-package '#:assembly.belief)
  (quiet-load "assembly/belief"))

(defpackage #:assembly.bench.contact
  (:use #:cl)
  (:local-nicknames (#:tf #:assembly.transforms) (#:b #:assembly.belief)
                    (#:core #:assembly.core)))
(in-package #:assembly.bench.contact)

(defun v (x y z) (tf:make-3d-vector x y z))
(defun p (x y z &optional (yaw 0d0)) (tf:make-pose (v x y z) (tf:rpy->quaternion 0 0 yaw)))
(defun turn (pose yaw)
  (tf:transform-pose (tf:make-transform (v 0 0 0) (tf:rpy->quaternion 0 0 yaw)) pose))

(defvar *rs*)
(defun rnd (lo hi) (+ lo (random (- hi lo) *rs*)))

(defun tip-hull (r)
  "A random convex hull whose only point furthest along +x is (R 0 0)."
  (cons :hull (cons (list r 0d0 0d0)
                    (loop repeat 12
                          collect (list (rnd (- r) (* 0.5d0 r)) (rnd (- r) r) (rnd (- r) r))))))

(defun box-hull (sx sy sz)
  "The hull of a box's corners plus random interior points."
  (let ((hx (/ sx 2)) (hy (/ sy 2)) (hz (/ sz 2)))
    (cons :hull (append (loop for x in (list (- hx) hx) append
                          (loop for y in (list (- hy) hy) append
                            (loop for z in (list (- hz) hz) collect (list x y z))))
                        (loop repeat 8 collect (list (rnd (- hx) hx) (rnd (- hy) hy) (rnd (- hz) hz)))))))

(defun random-case (kind)
  "(values TARGET-SHAPE TARGET-POSE MOVING-SHAPE MOVING-POSE F G), canonical +x."
  (let* ((g (rnd -0.025d0 0.025d0))
         (a (rnd 0.03d0 0.06d0))            ; target half size
         (tx 0.3d0) (z 0.05d0))
    (ecase kind
      (:box-box
       (let ((h (rnd 0.01d0 0.025d0)))
         (values (list :box (* 2 a) (* 2 a) (* 2 a)) (p tx 0 z)
                 (list :box (* 2 h) (* 2 h) (* 2 h))
                 (p (- tx a h g) (rnd (- (- a h)) (- a h)) z) (- tx a) g)))
      (:tilted-box
       (let* ((hx (rnd 0.01d0 0.02d0)) (hy (rnd 0.01d0 0.02d0)) (yaw (rnd -1.2d0 1.2d0))
              (e (+ (* hx (abs (cos yaw))) (* hy (abs (sin yaw))))))
         (values (list :box (* 2 a) (* 2 a) (* 2 a)) (p tx 0 z)
                 (list :box (* 2 hx) (* 2 hy) 0.02d0)
                 (p (- tx a e g) (rnd (* -0.5d0 a) (* 0.5d0 a)) z yaw) (- tx a) g)))
      (:hull-box
       (let ((r (rnd 0.01d0 0.025d0)))
         (values (list :box (* 2 a) (* 2 a) (* 2 a)) (p tx 0 z)
                 (tip-hull r) (p (- tx a r g) (rnd (* -0.8d0 a) (* 0.8d0 a)) z) (- tx a) g)))
      (:hull-hull
       (let ((r (rnd 0.01d0 0.025d0)))
         (values (box-hull (* 2 a) (* 2 a) (* 2 a)) (p tx 0 z)
                 (tip-hull r) (p (- tx a r g) (rnd (* -0.8d0 a) (* 0.8d0 a)) z) (- tx a) g)))
      (:tilted-target
       (let* ((phi (rnd -0.6d0 0.6d0)) (f (- tx (/ a (cos phi)))) (r (rnd 0.01d0 0.02d0))
              (oct (list :hull (list r 0 0) (list (- r) 0 0) (list 0 r 0) (list 0 (- r) 0)
                         (list 0 0 r) (list 0 0 (- r)))))
         ;; the octahedron's tip leads while the face is tilted by less than 45°
         (values (list :box (* 2 a) (* 2 a) (* 2 a)) (p tx 0 z phi)
                 oct (p (- f r g) 0 z) f g)))
      (:compound
       (let* ((wall (rnd 0.01d0 0.02d0)) (gap (rnd 0.03d0 0.05d0)) (depth (rnd 0.06d0 0.09d0))
              (h (rnd 0.005d0 (* 0.4d0 gap)))
              (shape (list :compound
                           (list (p 0 0 0) (list :box wall (+ gap (* 4 wall)) 0.06d0))
                           (list (p (- (/ (+ wall depth) 2)) (+ (/ gap 2) wall) 0)
                                 (list :box depth (* 2 wall) 0.06d0))
                           (list (p (- (/ (+ wall depth) 2)) (- (+ (/ gap 2) wall)) 0)
                                 (list :box depth (* 2 wall) 0.06d0))))
              (f (- tx (/ wall 2)))
              (g (rnd -0.025d0 (min 0.025d0 (- depth (* 2 h) 0.031d0)))))
         (values shape (p tx 0 z) (list :box (* 2 h) (* 2 h) 0.02d0)
                 (p (- f h g) (rnd (- h (/ gap 2)) (- (/ gap 2) h)) z) f g))))))

(defparameter *kinds* '(:box-box :tilted-box :hull-box :hull-hull :tilted-target :compound))
(defparameter *yaws* (list 0d0 (/ pi 2) pi (- (/ pi 2))))

(defun time-us (fn repeats)
  (let ((t0 (core:monotonic-microseconds)))
    (dotimes (i repeats) (funcall fn))
    (/ (- (core:monotonic-microseconds) t0) (float repeats 1d0))))

(defun run (cases seed)
  (let ((*rs* (sb-ext:seed-random-state seed))
        (stats (list :pseudo (list :err '() :perr '() :q '() :us '() :fail 0)
                     :exact (list :err '() :perr '() :q '() :us '() :fail 0))))
    (dotimes (i cases)
      (let ((kind (nth (mod i (length *kinds*)) *kinds*))
            (yaw (nth (mod (floor i (length *kinds*)) 4) *yaws*)))
        (multiple-value-bind (tshape tpose mshape mpose f g) (random-case kind)
          (b:with-belief-state (bs :name "bench")
            (b:add-object :target :target tshape (turn tpose yaw))
            (b:add-object :moving :held mshape (turn mpose yaw))
            (let ((u (v (cos yaw) (sin yaw) 0)))
              (loop for (method fn repeats) in `((:exact ,#'b:exact-contact-point 20)
                                                 (:pseudo ,#'b:pseudo-raycast-contact-point 2))
                    for s = (getf stats method)
                    do (handler-case
                           (multiple-value-bind (point travel queries)
                               (funcall fn :moving :target u)
                             (push (* 1d3 (abs (- travel g))) (getf s :err))
                             (push (* 1d3 (abs (- (tf:v-dot point u) f))) (getf s :perr))
                             (push queries (getf s :q))
                             (push (time-us (lambda () (funcall fn :moving :target u)) repeats)
                                   (getf s :us)))
                         (b:offset-too-big () (incf (getf s :fail))))
                       (setf (getf stats method) s)))))))
    stats))

(defun mean (xs) (if xs (/ (reduce #'+ xs) (length xs)) 0))

(defun summarize (s)
  (list :queries_per_estimate (float (mean (getf s :q)) 1d0)
        :us_per_estimate (float (mean (getf s :us)) 1d0)
        :error_mm_p50 (float (core:percentile (getf s :err) 50) 1d0)
        :error_mm_max (float (reduce #'max (getf s :err) :initial-value 0) 1d0)
        :point_error_mm_p50 (float (core:percentile (getf s :perr) 50) 1d0)
        :point_error_mm_max (float (reduce #'max (getf s :perr) :initial-value 0) 1d0)
        :estimates (length (getf s :err))
        :offset_too_big (getf s :fail)))

(let* ((options (core:parse-command-line (core:script-args)
                                         '((:cases :integer 240) (:seed :integer 4)
                                           (:json :string nil))))
       (cases (getf options :cases))
       (stats (run cases (getf options :seed)))
       (pseudo (summarize (getf stats :pseudo)))
       (exact (summarize (getf stats :exact)))
       (speedup (/ (getf pseudo :us_per_estimate) (max 1d-9 (getf exact :us_per_estimate)))))
  (format t "~&contact-point estimation, ~D random cases (~{~(~A~)~^, ~}; +-x, +-y)~%"
          cases *kinds*)
  (format t "~&~10A ~9@A ~11@A ~9@A ~9@A ~11@A ~11@A ~6@A~%" "method" "queries" "us/estim."
          "err p50" "err max" "point p50" "point max" "missed")
  (loop for (name s) in (list (list "pseudo" pseudo) (list "exact" exact))
        do (format t "~10A ~9,1F ~11,1F ~9,4F ~9,4F ~11,4F ~11,4F ~6D~%" name
                   (getf s :queries_per_estimate) (getf s :us_per_estimate)
                   (getf s :error_mm_p50) (getf s :error_mm_max)
                   (getf s :point_error_mm_p50) (getf s :point_error_mm_max)
                   (getf s :offset_too_big)))
  (format t "~&(errors in mm: travel along the direction; point = contact point's coordinate along it)~%")
  (format t "speedup of exact over pseudo: ~,1Fx~%" speedup)
  (when (getf options :json)
    (core:write-json-file (getf options :json)
                          (list :cases cases :seed (getf options :seed)
                                :shape_margin b:*shape-margin*
                                :pseudo_raycast pseudo :exact exact :speedup speedup))
    (format t "wrote ~A~%" (getf options :json))))
