;;;; The simulated clock.  Simulated time advances only when the physics is
;;;; stepped (by a motion, ROBOT-SLEEP or an explicit step), so a simulation
;;;; runs as fast as the CPU allows by default.  With a real-time factor the
;;;; stepping thread is paced against the wall clock instead.

(in-package #:assembly.sim)

(defstruct (sim-clock (:constructor %make-sim-clock (real-time-factor)))
  "Simulated seconds since the simulation began, and how to pace them.
REAL-TIME-FACTOR is NIL (as fast as possible) or a positive real: 1 runs in
real time, 2 twice as fast as real time.  The time is written only by the
thread that steps the world (under the robot's world lock) and may be read
from any thread."
  (time 0d0 :type double-float)
  (real-time-factor nil :type (or null double-float))
  ;; pacing anchor: (wall seconds . sim seconds) when pacing last (re)started
  (anchor nil))

(defun make-sim-clock (&key real-time-factor)
  "A clock at 0 s.  REAL-TIME-FACTOR: NIL (default, faster than real time) or
a positive real (1 = real time).  Signals INVALID-ARGUMENT otherwise."
  (when real-time-factor
    (unless (and (realp real-time-factor) (plusp real-time-factor)
                 (finite-real-p real-time-factor))
      (error 'invalid-argument :name 'real-time-factor :value real-time-factor
                               :expected "NIL or a positive real")))
  (%make-sim-clock (and real-time-factor (coerce real-time-factor 'double-float))))

(defun clock-now (clock)
  "Simulated seconds on CLOCK (a double).  Any thread."
  (sim-clock-time clock))

(defun clock-advance (clock dt)
  "Advance CLOCK by DT simulated seconds and return the new time.  Called by
the stepping thread only."
  (incf (sim-clock-time clock) dt))

(defun clock-restart-pacing (clock)
  "Forget the pacing anchor: the next CLOCK-PACE measures from now.  Called at
the start of every stepping run so idle time between motions is not caught up."
  (setf (sim-clock-anchor clock) nil))

(defun clock-pace (clock)
  "When CLOCK has a real-time factor, block until the wall clock has caught
up with the simulated time (relative to the pacing anchor).  Returns
immediately for an unpaced clock.  Preemptible (a plain SLEEP)."
  (let ((factor (sim-clock-real-time-factor clock)))
    (when factor
      (let ((anchor (sim-clock-anchor clock))
            (now (monotonic-seconds)))
        (if (null anchor)
            (setf (sim-clock-anchor clock) (cons now (sim-clock-time clock)))
            (let ((due (+ (car anchor) (/ (- (sim-clock-time clock) (cdr anchor)) factor))))
              (when (> due now)
                (sleep (- due now)))))))))
