;;;; Step sizes from the centre of pressure, kept honest by bracketing.
;;;;
;;;; The thesis moves a fixed 0.1 m (or whatever step) per trusted class.
;;;; The centre of pressure gives a direction and a size: when a hollow part
;;;; lands on a pin the contact point is the pin, so one estimate is enough.
;;;; When it lands with its rim on a wide target the contact sits at the rim
;;;; whatever the offset, and the size says nothing.  So each axis keeps an
;;;; interval known to contain the needed correction: every contact tells on
;;;; which side of the current correction the truth lies, and a proposal that
;;;; leaves the interval is replaced by bisection.  Either way the search
;;;; converges, in one step for pins and in log2(range / clearance) for rims.

(in-package #:assembly.plans)

(defstruct (cop-search (:constructor %make-cop-search))
  "State of a bracketing search over the lateral correction (UX UY, metres,
world frame) applied to a trajectory.  LO-/HI- bound the needed correction
per axis.  Not thread-safe."
  (ux 0d0 :type double-float) (uy 0d0 :type double-float)
  (lo-x 0d0 :type double-float) (hi-x 0d0 :type double-float)
  (lo-y 0d0 :type double-float) (hi-y 0d0 :type double-float)
  (radius 0d0 :type double-float)
  (gain 1d0 :type double-float)
  (min-share 0.3d0 :type double-float)
  (min-width 0d0 :type double-float)
  (max-step nil)
  (sign-x 0 :type fixnum) (sign-y 0 :type fixnum)       ; last needed direction
  (bisect-x nil) (bisect-y nil)                         ; a flip was seen
  (steps 0 :type fixnum))

(defun make-cop-search (&key (radius 0.04d0) (gain 1d0) (min-share 0.3d0) min-width max-step)
  "A search over corrections within RADIUS metres of the start on each axis.
GAIN scales the centre-of-pressure proposal; an axis whose share of the
estimate is below MIN-SHARE is left alone (that side did not touch).  When an
axis' interval shrinks below MIN-WIDTH (default RADIUS/20) — a misread
contact excluded the truth — it is reopened around the current correction.  MAX-STEP (m, or NIL) caps
one move per axis: on a wide target the rim contact's size means nothing
and a long jump can miss the target altogether."
  (let ((r (check-finite radius 'radius 'make-cop-search)))
    (unless (plusp r)
      (error 'invalid-argument :name 'radius :value radius :expected "a positive distance"))
    (%make-cop-search :lo-x (- r) :hi-x r :lo-y (- r) :hi-y r :radius r
                      :gain (check-finite gain 'gain) :min-share (ensure-double min-share)
                      :min-width (ensure-double (or min-width (/ r 20)))
                      :max-step (and max-step (ensure-double max-step)))))

(defun cop-search-correction (search)
  "The current correction of SEARCH: two values UX UY (metres)."
  (values (cop-search-ux search) (cop-search-uy search)))

(defun %axis-step (u lo hi e gain min-width radius bisect)
  "One axis: U the current correction, [LO, HI] the bracket, E the estimated
gripper offset on this axis, BISECT true once the estimates on this axis
have flipped sign (the rim regime: sizes say nothing, halve the bracket).
Returns new U, LO, HI."
  (let ((needed-up (minusp e)))         ; gripper off to -: correct towards +
    (if needed-up (setf lo (max lo u)) (setf hi (min hi u)))
    (when (< (- hi lo) min-width)
      ;; the bracket excludes the truth (a misread contact): reopen it
      (setf lo (- u (/ radius 4)) hi (+ u (/ radius 4))))
    (let ((proposal (- u (* gain e))))
      (values (cond (bisect (/ (+ lo hi) 2))
                    ((< lo proposal hi) proposal)
                    (needed-up (/ (+ (max u lo) hi) 2))
                    (t (/ (+ lo (min u hi)) 2)))
              lo hi))))

(defun %cap (u new max-step)
  (if (and max-step (> (abs (- new u)) max-step))
      (+ u (* (signum (- new u)) max-step))
      new))

(defun cop-search-next (search dx dy)
  "Feed SEARCH the estimated gripper offset (DX DY) of one contact (e.g. from
COP-OFFSET-ESTIMATE) and return the new correction UX UY to apply to the
original trajectory.  NIL offsets (no usable estimate) change nothing."
  (when (and dx dy)
    (let* ((m (max (abs dx) (abs dy)))
           (share (cop-search-min-share search)))
      (incf (cop-search-steps search))
      (when (plusp m)
        (when (>= (abs dx) (* share m))
          (let ((sign (if (minusp dx) 1 -1)))
            (when (= sign (- (cop-search-sign-x search))) (setf (cop-search-bisect-x search) t))
            (setf (cop-search-sign-x search) sign))
          (multiple-value-bind (u lo hi)
              (%axis-step (cop-search-ux search) (cop-search-lo-x search)
                          (cop-search-hi-x search) dx (cop-search-gain search)
                          (cop-search-min-width search) (cop-search-radius search)
                          (cop-search-bisect-x search))
            (setf (cop-search-ux search) (%cap (cop-search-ux search) u (cop-search-max-step search))
                  (cop-search-lo-x search) lo
                  (cop-search-hi-x search) hi)))
        (when (>= (abs dy) (* share m))
          (let ((sign (if (minusp dy) 1 -1)))
            (when (= sign (- (cop-search-sign-y search))) (setf (cop-search-bisect-y search) t))
            (setf (cop-search-sign-y search) sign))
          (multiple-value-bind (u lo hi)
              (%axis-step (cop-search-uy search) (cop-search-lo-y search)
                          (cop-search-hi-y search) dy (cop-search-gain search)
                          (cop-search-min-width search) (cop-search-radius search)
                          (cop-search-bisect-y search))
            (setf (cop-search-uy search) (%cap (cop-search-uy search) u (cop-search-max-step search))
                  (cop-search-lo-y search) lo
                  (cop-search-hi-y search) hi))))))
  (cop-search-correction search))
