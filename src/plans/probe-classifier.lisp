;;;; The probing classifier: when one push's centre of pressure does not
;;;; tell where the gripper is off, push again a few millimetres aside and
;;;; read the pushes together through the believed geometry.
;;;;
;;;; A flat peg end resting wholly on a flat block presses about its own
;;;; axis wherever it is; overhanging the block's outer edge it presses
;;;; toward the hole, just as it does beside the hole's edge on the other
;;;; side.  One push cannot tell these apart (thesis §4.1.2 reads only its
;;;; torques), but the believed shapes of the held part and the target can
;;;; predict, for every candidate offset, what a push would show: whether
;;;; it meets anything before the end of its path, how much higher or lower
;;;; than another push it stops, and where the contact lies relative to the
;;;; part.  A CONTACT-MODEL holds those predictions on a millimetre grid of
;;;; offsets (from vertical extents of the believed shapes: a height map of
;;;; the target's top and of the held part's underside).  A PROBE-BELIEF
;;;; weighs the candidate offsets by the pushes observed so far; the next
;;;; sideways shift is the one whose predicted outcome leaves the least
;;;; expected uncertainty about the offset class.  Nothing here knows a
;;;; part: the shapes decide.

(in-package #:assembly.plans)

;;; Vertical extents of believed shapes

(defun %slab (p d lo hi tmin tmax)
  "Clip the line parameter interval [TMIN, TMAX] of P + t·D to LO <= x <= HI."
  (if (< (abs d) 1d-12)
      (if (<= lo p hi) (values tmin tmax) (values nil nil))
      (let* ((a (/ (- lo p) d)) (b (/ (- hi p) d)))
        (when (> a b) (rotatef a b))
        (let ((t0 (max tmin a)) (t1 (min tmax b)))
          (if (<= t0 t1) (values t0 t1) (values nil nil))))))

(defun %leaf-extent (shape pose px py)
  "Where the vertical line through (PX PY) crosses the primitive SHAPE at
POSE: two values ZMIN ZMAX (world z), or NIL NIL when it misses."
  (let* ((q (q-inv (orientation pose)))
         (o (origin pose))
         (p (rotate q (make-3d-vector (- px (x o)) (- py (y o)) (- (z o)))))
         (d (rotate q (make-3d-vector 0 0 1)))
         (big 1d3))
    (ecase (first shape)
      (:box
       (destructuring-bind (sx sy sz) (mapcar #'ensure-double (rest shape))
         (multiple-value-bind (t0 t1) (%slab (x p) (x d) (- (/ sx 2)) (/ sx 2) (- big) big)
           (when t0
             (multiple-value-setq (t0 t1) (%slab (y p) (y d) (- (/ sy 2)) (/ sy 2) t0 t1)))
           (when t0
             (multiple-value-setq (t0 t1) (%slab (z p) (z d) (- (/ sz 2)) (/ sz 2) t0 t1)))
           (values t0 t1))))
      (:cylinder                        ; axis along the local z
       (destructuring-bind (r h) (mapcar #'ensure-double (rest shape))
         (let* ((a (+ (expt (x d) 2) (expt (y d) 2)))
                (b (* 2 (+ (* (x p) (x d)) (* (y p) (y d)))))
                (c (- (+ (expt (x p) 2) (expt (y p) 2)) (* r r))))
           (multiple-value-bind (t0 t1)
               (if (< a 1d-12)
                   (if (<= c 0d0) (values (- big) big) (values nil nil))
                   (let ((disc (- (* b b) (* 4 a c))))
                     (if (minusp disc)
                         (values nil nil)
                         (values (/ (- (- b) (sqrt disc)) (* 2 a))
                                 (/ (+ (- b) (sqrt disc)) (* 2 a))))))
             (if t0 (%slab (z p) (z d) (- (/ h 2)) (/ h 2) t0 t1) (values nil nil)))))))))

(defun shape-vertical-extent (shape pose px py)
  "The lowest and highest world z (two values, or NIL NIL) at which the
vertical line through (PX PY) meets SHAPE (shape data: (:BOX SX SY SZ),
(:CYLINDER R H) along its local z, or (:COMPOUND (POSE SHAPE) …)) placed at
POSE in :map.  Other shapes signal INVALID-ARGUMENT."
  (case (and (consp shape) (first shape))
    ((:box :cylinder) (%leaf-extent shape pose px py))
    (:compound
     (let ((lo nil) (hi nil) (tf (pose->transform pose)))
       (dolist (child (rest shape) (values lo hi))
         (multiple-value-bind (a b)
             (shape-vertical-extent (second child)
                                    (transform-pose tf (first child)) px py)
           (when a
             (setf lo (if lo (min lo a) a) hi (if hi (max hi b) b)))))))
    (t (error 'invalid-argument :name 'shape :value shape
                                :expected "box, cylinder or compound shape data"))))

;;; The contact model: predicted pushes on a grid of offsets

(defstruct (contact-model (:constructor %make-contact-model))
  "Predicted pushes of a held part onto a target for relative offsets on a
square grid: cell I J is the held part displaced by ((I−N)·CELL, (J−N)·CELL)
from its seated pose.  GAP: how far above its seat the part stops (m; −1
when it meets nothing at all); RX RY: the predicted centre of
pressure relative to the part's frame origin (m)."
  (n 0 :type fixnum) (cell 0.001d0 :type double-float)
  gap rx ry)

(defparameter *probe-sample* 0.0005d0
  "Spacing (m) of the height-map samples of the contact model.")

(defparameter *probe-contact-band* 0.0003d0
  "Footprint points within this height (m) of the lowest gap count as
touching when the contact model places the centre of pressure.")

(defparameter +probe-directions+
  (loop for k below 16 collect (cons (cos (* k (/ pi 8))) (sin (* k (/ pi 8)))))
  "Sixteen unit directions for the separating-direction test of %LOAD-LINE-POINT.")

(defun %load-line-point (fi fj fz top x0 y0 oi oj best)
  "Where the push presses (two values, in samples relative to the part's
origin): the part is pushed along its own axis through a compliant wrist,
so while the axis stands over the contact region (inside its convex hull,
tested against sixteen separating directions) the centre of pressure stays
on the axis; otherwise the part tips onto the region's point nearest the
axis.  FI FJ FZ: the underside samples (indices from X0 Y0, heights), TOP
the target's height map, OI OJ the offset of the map, BEST the lowest gap."
  (let ((pts '()))
    (dotimes (k (length fz))
      (let ((g (- (aref fz k) (aref top (+ (aref fi k) oi) (+ (aref fj k) oj)))))
        (when (<= g (+ best (/ *probe-contact-band* 1)))
          (push (cons (+ (aref fi k) x0) (+ (aref fj k) y0)) pts))))
    (cond ((null pts) (values 0d0 0d0))
          ((notany (lambda (u)
                     (every (lambda (p) (> (+ (* (car u) (car p)) (* (cdr u) (cdr p))) 0.5d0)) pts))
                   +probe-directions+)
           (values 0d0 0d0))
          (t (let ((near (first pts)))
               (dolist (p pts)
                 (when (< (+ (expt (car p) 2) (expt (cdr p) 2))
                          (+ (expt (car near) 2) (expt (cdr near) 2)))
                   (setf near p)))
               (values (float (car near) 1d0) (float (cdr near) 1d0)))))))

(defun make-contact-model (held-shape held-pose target-shape target-pose
                           &key (radius 0.04d0) (cell 0.001d0) (sample *probe-sample*)
                             (extent 0.06d0))
  "Predict the pushes of HELD-SHAPE seated at HELD-POSE (the held part's
believed goal pose) onto TARGET-SHAPE at TARGET-POSE for every relative
offset up to RADIUS (m) on a grid of CELL (a multiple of SAMPLE); the held
part's underside is scanned EXTENT (m) round its origin.  Pure geometry
from shape data, no physics; takes tens of milliseconds at airplane scale."
  (let* ((step (max 1 (round cell sample)))
         (n (ceiling radius cell))
         (span (* n step))
         (ox (x (origin held-pose))) (oy (y (origin held-pose)))
         (foot '()) (x0 0) (x1 0) (y0 0) (y1 0))
    ;; the held part's underside on the sample grid around its origin
    (let ((reach (ceiling extent sample)))
      (loop for i from (- reach) to reach
            do (loop for j from (- reach) to reach
                     for px = (+ ox (* i sample)) for py = (+ oy (* j sample))
                     do (let ((lo (shape-vertical-extent held-shape held-pose px py)))
                          (when lo
                            (push (list i j lo) foot)
                            (setf x0 (min x0 i) x1 (max x1 i) y0 (min y0 j) y1 (max y1 j)))))))
    (let* ((w (+ (- x1 x0) (* 2 span) 1)) (h (+ (- y1 y0) (* 2 span) 1))
           (top (make-array (list w h) :element-type 'double-float
                                       :initial-element most-negative-double-float))
           (m (+ (* 2 n) 1))
           (gap (make-array (list m m) :element-type 'double-float))
           (rx (make-array (list m m) :element-type 'double-float))
           (ry (make-array (list m m) :element-type 'double-float))
           (fi (map 'vector (lambda (f) (- (first f) x0)) foot))
           (fj (map 'vector (lambda (f) (- (second f) y0)) foot))
           (fz (map 'vector #'third foot)))
      (dotimes (a w)
        (dotimes (b h)
          (let ((hi (nth-value 1 (shape-vertical-extent
                                  target-shape target-pose
                                  (+ ox (* (+ a x0 (- span)) sample))
                                  (+ oy (* (+ b y0 (- span)) sample))))))
            (when hi (setf (aref top a b) hi)))))
      (dotimes (ci m)
        (dotimes (cj m)
          (let ((di (* (- ci n) step)) (dj (* (- cj n) step)) (best most-positive-double-float))
            (dotimes (k (length fz))
              (let ((g (- (aref fz k) (aref top (+ (aref fi k) span di) (+ (aref fj k) span dj)))))
                (when (< g best) (setf best g))))
            (multiple-value-bind (cx cy)
                (%load-line-point fi fj fz top x0 y0 (+ span di) (+ span dj) best)
              (setf (aref gap ci cj) (max -1d0 (- best))
                    (aref rx ci cj) (* cx sample)
                    (aref ry ci cj) (* cy sample))))))
      (%make-contact-model :n n :cell (* step sample) :gap gap :rx rx :ry ry))))

(defun contact-model-predict (model dx dy)
  "The predicted push of MODEL at the relative offset (DX DY) (m, rounded to
the grid): three values GAP RX RY, or NIL when the offset is off the grid."
  (let* ((n (contact-model-n model)) (c (contact-model-cell model))
         (i (+ n (round dx c))) (j (+ n (round dy c))))
    (when (and (<= 0 i (* 2 n)) (<= 0 j (* 2 n)))
      (values (aref (contact-model-gap model) i j)
              (aref (contact-model-rx model) i j)
              (aref (contact-model-ry model) i j)))))

;;; The belief over offsets and the probe pushes

(defparameter *probe-noise*
  '(:cop 0.0012d0 :height 0.0015d0 :reach 0d0 :softness 0.0007d0 :outlier 0.05d0)
  "How a push's reading scatters about the contact model's prediction: the
centre of pressure by :COP (m, per axis), the contact height relative to
another push by :HEIGHT (m); the push meets something when its predicted
stop height above its seat exceeds :REACH (m, the path ends at the seat)
with a logistic :SOFTNESS (m); :OUTLIER is the
floor of each Gaussian term (relative to its peak), so one odd reading
cannot rule a candidate out.")

(defstruct (probe-belief (:constructor %make-probe-belief))
  "Candidate gripper offsets (DX DY vectors, m) on the contact MODEL's grid
within the prior radius, their log-weights, and the OBSERVATIONS so far:
a list of (SX SY READING), READING (:CONTACT Z RX RY) or (:NONE), SX SY the
gripper's sideways shift for that push (m)."
  model dx dy logw (observations '()))

(defun make-probe-belief (model &key (radius 0.03d0))
  "A uniform PROBE-BELIEF over the offsets of MODEL's grid within RADIUS (m)."
  (let* ((c (contact-model-cell model)) (n (floor radius c)) (dx '()) (dy '()))
    (loop for i from (- n) to n
          do (loop for j from (- n) to n
                   when (<= (+ (* i i) (* j j)) (* n n))
                     do (push (* i c) dx) (push (* j c) dy)))
    (%make-probe-belief :model model :dx (coerce dx 'vector) :dy (coerce dy 'vector)
                        :logw (make-array (length dx) :initial-element 0d0))))

(defun %soft-gauss (d2 sigma floor)
  (log (+ (exp (- (/ d2 (* 2 sigma sigma)))) floor)))

(defun %reading-term (model sx sy reading ref cx cy)
  "Log-likelihood of one READING made with the gripper shifted (SX SY), for
the gripper truly off by (CX CY); REF is the reference contact (SX SY Z) the
contact heights are compared with, or NIL."
  (let ((cop (getf *probe-noise* :cop 0.0012d0)) (height (getf *probe-noise* :height 0.0015d0))
        (reach (getf *probe-noise* :reach 0d0)) (softness (getf *probe-noise* :softness 0.0007d0))
        (outlier (getf *probe-noise* :outlier 0.05d0)))
    (multiple-value-bind (gap rx ry) (contact-model-predict model (+ cx sx) (+ cy sy))
      (let* ((gap (or gap -1d0))
             (pc (/ 1d0 (+ 1d0 (exp (min 50d0 (/ (- reach gap) softness)))))))
        (if (eq (first reading) :none)
            (log (max 1d-3 (- 1d0 pc)))
            (destructuring-bind (z mx my) (rest reading)
              (+ (log (max 1d-3 pc))
                 (if rx (%soft-gauss (+ (expt (- mx rx) 2) (expt (- my ry) 2)) cop outlier) 0d0)
                 (if ref
                     (let ((ref-gap (or (contact-model-predict model (+ cx (first ref)) (+ cy (second ref)))
                                        -1d0)))
                       (%soft-gauss (expt (- (- z (third ref)) (- gap ref-gap)) 2) height outlier))
                     0d0))))))))

(defun %reference (observations)
  "The first contact of OBSERVATIONS as (SX SY Z), or NIL."
  (loop for (sx sy reading) in observations
        when (eq (first reading) :contact) return (list sx sy (second reading))))

(defun %log-likelihood (model observations cx cy)
  "Log-likelihood of OBSERVATIONS for the gripper truly off by (CX CY): the
first contact is the height reference of the later ones."
  (let ((ref nil) (ll 0d0))
    (loop for (sx sy reading) in observations
          do (incf ll (%reading-term model sx sy reading ref cx cy))
             (when (and (null ref) (eq (first reading) :contact))
               (setf ref (list sx sy (second reading)))))
    ll))

(defun probe-belief-observe (belief sx sy reading)
  "Add the push made with the gripper shifted (SX SY) (m) sideways and its
READING ((:CONTACT Z RX RY): contact height of the gripper, centre of
pressure relative to the part's frame origin; or (:NONE): nothing met
before the path's end) to BELIEF, and re-weigh its candidates.  Returns
BELIEF."
  (setf (probe-belief-observations belief)
        (append (probe-belief-observations belief) (list (list sx sy reading))))
  (let ((model (probe-belief-model belief)) (obs (probe-belief-observations belief)))
    (dotimes (k (length (probe-belief-logw belief)) belief)
      (setf (aref (probe-belief-logw belief) k)
            (%log-likelihood model obs (aref (probe-belief-dx belief) k)
                             (aref (probe-belief-dy belief) k))))))

(defun %weights (belief)
  (let* ((lw (probe-belief-logw belief)) (mx (reduce #'max lw))
         (w (map 'vector (lambda (l) (exp (- l mx))) lw)) (s (reduce #'+ w)))
    (map 'vector (lambda (v) (/ v s)) w)))

(defun probe-belief-classes (belief)
  "The posterior probability of each offset class under BELIEF: a plist
(:+X-OFF p …) over +OFFSET-CLASSES+ (the centred candidate counts for none)."
  (let ((w (%weights belief)) (acc (list :+x-off 0d0 :-x-off 0d0 :+y-off 0d0 :-y-off 0d0)))
    (dotimes (k (length w) acc)
      (let ((c (vector->offset-class (aref (probe-belief-dx belief) k)
                                     (aref (probe-belief-dy belief) k))))
        (when c (incf (getf acc c) (aref w k)))))))

(defun probe-belief-best (belief)
  "The most probable offset class of BELIEF and its probability."
  (let ((best nil) (p -1d0))
    (loop for (c v) on (probe-belief-classes belief) by #'cddr
          when (> v p) do (setf best c p v))
    (values best p)))

(defun %class-entropy (weights classes)
  (let ((acc (make-array 4 :initial-element 0d0)) (s (reduce #'+ weights)))
    (dotimes (k (length weights))
      (let ((c (aref classes k)))
        (when c (incf (aref acc c) (aref weights k)))))
    (loop for v across acc when (> v 0d0) sum (let ((p (/ v s))) (- (* p (log p)))))))

(defun choose-probe-shift (belief shifts &key (keep 150))
  "Of SHIFTS (a list of (SX . SY), m), the sideways shift whose push is
expected to leave the least uncertainty about the offset class: each of
the KEEP most probable candidates in turn is taken as the truth, its
noise-free predicted reading is added, and the class entropy of the
re-weighed candidates is averaged over their weights (over an even
subsample of at most KEEP of the candidates within 10^-3 of the best).  Two values: the
shift and that expected entropy (nats)."
  (let* ((w (%weights belief))
         (top (reduce #'max w))
         (live (loop for k below (length w) when (> (aref w k) (* 1d-3 top)) collect k))
         ;; an even subsample of the plausible candidates, weights renormalised
         (order (let ((every (max 1 (ceiling (length live) keep))))
                  (loop for k in live for i from 0 when (zerop (mod i every)) collect k)))
         (model (probe-belief-model belief))
         (ref (%reference (probe-belief-observations belief)))
         (cx (map 'vector (lambda (k) (aref (probe-belief-dx belief) k)) order))
         (cy (map 'vector (lambda (k) (aref (probe-belief-dy belief) k)) order))
         (pw (let ((v (map 'vector (lambda (k) (aref w k)) order)))
               (let ((sum (reduce #'+ v))) (map 'vector (lambda (x) (/ x sum)) v))))
         (cls (map 'vector (lambda (k)
                             (position (vector->offset-class (aref (probe-belief-dx belief) k)
                                                             (aref (probe-belief-dy belief) k))
                                       +offset-classes+))
                   order))
         (m (length pw)) (post (make-array m :element-type 'double-float))
         (best nil) (best-h most-positive-double-float))
    (dolist (s shifts (values best best-h))
      (let ((h 0d0))
        (dotimes (a m)
          (let ((reading
                  (multiple-value-bind (gap rx ry)
                      (contact-model-predict model (+ (aref cx a) (car s)) (+ (aref cy a) (cdr s)))
                    (if (and gap (> gap (getf *probe-noise* :reach)))
                        (list :contact
                              (if ref
                                  (+ (third ref) gap
                                     (- (or (contact-model-predict model (+ (aref cx a) (first ref))
                                                                   (+ (aref cy a) (second ref)))
                                            0d0)))
                                  0d0)
                              rx ry)
                        (list :none)))))
            (dotimes (b m)
              (setf (aref post b)
                    (* (aref pw b) (exp (%reading-term model (car s) (cdr s) reading ref
                                                       (aref cx b) (aref cy b))))))
            (incf h (* (aref pw a) (%class-entropy post cls)))))
        (when (< h best-h) (setf best s best-h h))))))
