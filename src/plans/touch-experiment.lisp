;;;; The touch experiment (thesis §4.2.2, Table 4.3) as batch trials on the
;;;; simulated robot: a target truly off its believed pose (20–30 mm in a
;;;; random direction, optionally a few degrees of yaw), corrected by
;;;; touching it with one of *TOUCH-METHODS*; residuals read from the truth.

(in-package #:assembly.plans)

;;; Scenarios

(defparameter *touch-scenarios*
  '(;; thesis test (1): bare fingertips touch the MDF board from the front
    ;; and the left before the chassis is picked up
    (:board-bare :target :board :height -0.01d0 :directions (:+x :-y)
     :yaw (:+x 0.15d0))
    ;; (2): the chassis in the gripper touches the horizontal holder from
    ;; the front and the left before it is put on the pedestal; the chassis'
    ;; bottom 5 mm above the board
    (:holder-with-chassis :target :horizontal-holder :held :chassis
     :height 0.043d0 :directions (:+x :-y) :yaw nil)
    ;; (3): bare fingertips touch the bottom-wing on its holder from the
    ;; left and the front
    (:bottom-wing-bare :target :bottom-wing :height 0.023d0 :directions (:-y :+x)
     :yaw (:+x 0.06d0))
    ;; (4): bare fingertips touch the chassis seated on the horizontal
    ;; holder from the left (its long side) and the front (its 30 mm rear)
    (:chassis-on-holder-bare :target :chassis :on :chassis-on-holder :height 0.06d0
     :directions (:-y :+x) :yaw (:-y 0.05d0))
    ;; not in Table 4.3: the holder's base block with bare fingertips
    (:holder-bare :target :horizontal-holder :height 0.03d0 :directions (:+x :+y)
     :yaw (:+x 0.015d0)))
  "Touch scenarios: (NAME :TARGET object :HELD part-in-the-gripper-or-NIL
:ON step-that-seats-the-target :HEIGHT tool-z :DIRECTIONS (first-axis
second-axis), in the thesis' order :YAW (direction spread) or NIL).  The
first four are thesis §4.2.2's tests (1)–(4) (front = :+X, left = :-Y,
§3.3.2); Table 4.3 measured (1) and (2).  :YAW is the face TOUCH-YAW uses (a long flat face,
bare fingertips only: a held part meets a turned face at a corner).")

(defparameter *table-4-3-scenarios*
  '(:board-bare :holder-with-chassis :bottom-wing-bare :chassis-on-holder-bare)
  "The scenarios scripts/experiment touch runs by default.")

(defparameter *touch-methods* '(:none :thesis :exact :exact-both-sides :exact-both-sides+yaw)
  "Touch methods compared: no touch; the thesis (pseudo ray cast, two touches
per side, one side per axis); the exact estimate, the same touches; the
exact estimate from both sides of each axis; and that after a coarse touch
per axis and a yaw correction from two touches on one face (TOUCH-YAW).")

(defun %turn-pose (pose yaw)
  "POSE turned by YAW (radians) about its own vertical axis."
  (if (zerop yaw)
      pose
      (make-pose (origin pose) (q* (axis-angle->quaternion (make-3d-vector 0 0 1) yaw)
                                   (orientation pose)))))

(defun %touch-rig (scenario offset &key (yaw 0d0))
  "The rig of touch SCENARIO: the target truly OFFSET (DX . DY) from its
belief and turned by YAW, the held part (if any) in the gripper above it."
  (let* ((spec (or (rest (assoc scenario *touch-scenarios*))
                   (error 'invalid-argument :name 'scenario :value scenario
                                            :expected "a scenario of *TOUCH-SCENARIOS*")))
         (scene (load-scene))
         (target (scene-object scene (getf spec :target)))
         (pose (if (getf spec :on)
                   (let ((step (scene-step scene (getf spec :on))))
                     (step-goal-pose step (getf (scene-object scene (getf step :target)) :pose)))
                   (getf target :pose)))
         (true (%turn-pose (translate-pose pose :x (car offset) :y (cdr offset)) yaw))
         (held (and (getf spec :held) (scene-object scene (getf spec :held))))
         ;; a held part waits where it would be put on the target, 5 cm up
         (held-pose (and held
                         (let ((step (find-if (lambda (s) (and (eq (getf s :held) (getf held :name))
                                                                (eq (getf s :target) (getf target :name))))
                                              (scene-steps scene))))
                           (translate-pose (if step (step-goal-pose step pose) pose) :z 0.05d0)))))
    (list* :objects (append (list (list :name (getf target :name) :type (getf target :type)
                                        :shape (getf target :shape) :pose true))
                            (and held (list (list :name (getf held :name) :type (getf held :type)
                                                  :shape (getf held :shape) :pose held-pose))))
           :target (getf target :name) :believed-target pose
           :height (getf spec :height) :directions (getf spec :directions) :yaw (getf spec :yaw)
           (if held
               (list :held (getf held :name) :grasp (getf held :grasp))
               (list :gripper-pose
                     (make-pose (v+ (origin pose) (make-3d-vector -0.1d0 -0.1d0 0.12d0))
                                (axis-angle->quaternion (make-3d-vector 1 0 0) pi)))))))

;;; One trial

(defun %wrap-angle (a)
  (let ((a (mod (+ a pi) (* 2 pi)))) (- a pi)))

(defun %touch-with (method rig rs)
  "Correct the rig's target with METHOD; returns the number of touches."
  (let ((target (getf rig :target)) (height (getf rig :height)) (touches 0))
    (flet ((one-side (dir n m)
             (touch target dir :method m :height height :touches n :random-state rs)
             (incf touches n))
           (both (dir)
             (touch-both-sides target dir :method :exact :random-state rs :height height)
             (incf touches 4)))
      (ecase method
        (:none)
        (:thesis (dolist (d (getf rig :directions)) (one-side d 2 :pseudo-raycast)))
        (:exact (dolist (d (getf rig :directions)) (one-side d 2 :exact)))
        (:exact-both-sides (dolist (d (getf rig :directions)) (both d)))
        (:exact-both-sides+yaw
         (destructuring-bind (&optional yaw-dir spread) (getf rig :yaw)
           (when yaw-dir
             ;; coarse translation first, so that both yaw touches land on the face
             (dolist (d (getf rig :directions)) (one-side d 1 :exact))
             (touch-yaw target yaw-dir :spread spread :height height :random-state rs)
             (incf touches 2))
           (dolist (d (getf rig :directions)) (both d))))))
    touches))

(defun %reshape-belief (names shapes)
  "Give the belief objects NAMES their shapes under *SCENE-SHAPES* SHAPES
(the true world keeps its own), keeping pose, holder and attachment."
  (let ((scene (let ((*scene-shapes* shapes)) (load-scene))))
    (dolist (name names)
      (let ((pose (belief:object-pose name)) (type (belief:object-type name))
            (parent (belief:object-holder name)) (kind (belief:object-attachment-kind name))
            (children (belief:object-children name)))
        (belief:remove-object name)
        (belief:add-object name type (getf (scene-object scene name) :shape) pose)
        (when parent (belief:attach-object name parent :kind kind))
        (dolist (c children) (belief:attach-object c name))))))

(defun touch-trial (&key (scenario :holder-bare) (method :exact) (sensor :ideal) (seed 0)
                         offset (yaw-deg 0d0) yaw (shapes :primitives))
  "One touch trial: the target of SCENARIO truly 20–30 mm off (random
direction from SEED, or OFFSET (DX . DY) m) from its belief, and turned by
YAW radians (default: a random sign times a uniform magnitude in
[YAW-DEG/2, YAW-DEG] degrees); correct the belief with METHOD (see
*TOUCH-METHODS*).  SHAPES (as *SCENE-SHAPES*: :PRIMITIVES :HULLS :MESHES) shapes the belief's
target and held part; the true world has the primitives (nominal surfaces,
as the real parts), or with :MESHES the same meshes.
Returns :ERROR-X-MM :ERROR-Y-MM (belief − truth after), :ERROR-YAW-DEG,
:BEFORE-X-MM :BEFORE-Y-MM :BEFORE-YAW-DEG, :TOUCHES, :MISSED (the plan
failure's text, or NIL)."
  (let* ((*scene-shapes* (if (eq shapes :meshes) :meshes :primitives))
         (rs (sb-ext:seed-random-state seed))
         (offset (or offset (random-planar-offset rs 0.02d0 0.03d0)))
         (yaw (or yaw (let ((m (* (/ pi 180) yaw-deg (+ 0.5d0 (random 0.5d0 rs)))))
                        (if (zerop (random 2 rs)) m (- m)))))
         (rig (%touch-rig scenario offset :yaw yaw))
         (target (getf rig :target)) (touches 0) (missed nil))
    (with-trial-world (robot belief rig :sensor sensor :seed seed)
      (unless (eq shapes *scene-shapes*)
        (%reshape-belief (remove nil (list target (getf rig :held))) shapes))
      (handler-case (setf touches (%touch-with method rig rs))
        (plan-failure (e)
          (setf missed (princ-to-string e))
          (when *trial-debug* (format *error-output* "~&touch failure: ~A~%" e))))
      (let* ((bp (belief:object-pose target)) (tp (%true-pose robot target))
             (b (origin bp)) (tr (origin tp)) (b0 (getf rig :believed-target)))
        (list :error-x-mm (* 1000 (- (x b) (x tr))) :error-y-mm (* 1000 (- (y b) (y tr)))
              :error-yaw-deg (* (/ 180 pi) (%wrap-angle (- (pose-yaw bp) (pose-yaw tp))))
              :before-x-mm (* 1000 (- (x (origin b0)) (x tr)))
              :before-y-mm (* 1000 (- (y (origin b0)) (y tr)))
              :before-yaw-deg (* (/ 180 pi) (%wrap-angle (- (pose-yaw b0) (pose-yaw tp))))
              :touches touches :missed missed)))))

;;; scripts/experiment touch

(defparameter +touch-options+
  '((:trials :integer 30) (:seed :integer 1) (:sensor ("ideal" "realistic") :realistic)
    (:scenario :string "table-4-3") (:method :string "all") (:yaw-deg :real 0d0)
    (:shapes ("primitives" "hulls") :hulls) (:meshes :flag nil)
    (:json :string nil) (:log :string nil) (:workers :integer 2)
    (:figures :string "results/") (:no-figures :flag nil))
  "Options of scripts/experiment touch (--trials per scenario and method).
--scenario table-4-3 (the thesis' four), all, or one name; --method all or
one of *TOUCH-METHODS*; --yaw-deg D gives every target a yaw error of
D/2–D degrees; --shapes hulls (default: margins outside, as on the
thesis' meshes) or primitives; --meshes uses the STL meshes for the parts
that name one; the residual figure goes to --figures (default results/)
unless --no-figures.")

(defun %pick (name all &key (what "scenario") aliases)
  (cond ((string-equal name "all") all)
        ((assoc name aliases :test #'string-equal) (cdr (assoc name aliases :test #'string-equal)))
        (t (let ((k (find name all :test #'string-equal)))
             (unless k
               (error 'bad-command-line
                      :argument name
                      :reason (format nil "unknown ~A; known: all~{ ~(~A~)~}~{ ~A~}" what all
                                      (mapcar #'car aliases))))
             (list k)))))

(defun touch-summary (results)
  "Per-axis figures (mm, degrees) of touch-trial RESULTS: a plist with
:ERROR_MM_P95_X :ERROR_MM_P95_Y :ERROR_MM_P50_X :ERROR_MM_P50_Y
:ERROR_YAW_DEG_P95 :ERROR_YAW_DEG_P50 :MISSED :N."
  (flet ((stat (key p) (if results (percentile (mapcar (lambda (r) (abs (getf r key))) results) p) 0d0)))
    (list :error_mm_p95_x (stat :error-x-mm 95) :error_mm_p95_y (stat :error-y-mm 95)
          :error_mm_p50_x (stat :error-x-mm 50) :error_mm_p50_y (stat :error-y-mm 50)
          :error_yaw_deg_p95 (stat :error-yaw-deg 95) :error_yaw_deg_p50 (stat :error-yaw-deg 50)
          :missed (count-if (lambda (r) (getf r :missed)) results) :n (length results))))

(defun run-touch-experiment (args)
  "scripts/experiment touch [options] (see +TOUCH-OPTIONS+): run the touch
trials, print a table per scenario and method, write --json.  Returns the
per-method summaries."
  (let* ((o (parse-command-line args +touch-options+))
         (scenarios (%pick (getf o :scenario) (mapcar #'first *touch-scenarios*)
                           :aliases (list (cons "table-4-3" *table-4-3-scenarios*))))
         (methods (%pick (getf o :method) *touch-methods* :what "method"))
         (shapes (if (getf o :meshes) :meshes (getf o :shapes)))
         (jobs (loop for sc in scenarios
                     append (loop for m in methods
                                  append (loop for k below (getf o :trials) collect (list sc m k)))))
         (t0 (monotonic-seconds))
         (results (with-log-file ((getf o :log))
                    (run-trials (length jobs)
                                (lambda (i)
                                  (destructuring-bind (sc m k) (nth i jobs)
                                    (list* :scenario sc :method m
                                           (touch-trial :scenario sc :method m :sensor (getf o :sensor)
                                                        :seed (+ (getf o :seed) k) :shapes shapes
                                                        :yaw-deg (getf o :yaw-deg)))))
                                :label "touch" :workers (getf o :workers))))
         (wall (- (monotonic-seconds) t0))
         (json '()))
    (format t "~&~%Touch (thesis Table 4.3): |belief - truth| after touching, ~(~A~) sensor, ~(~A~) belief shapes, initial offsets 20-30 mm~A, ~D trials each from seed ~D~%"
            (getf o :sensor) shapes
            (if (plusp (getf o :yaw-deg))
                (format nil ", yaw ~,1F-~,1F deg" (/ (getf o :yaw-deg) 2) (getf o :yaw-deg))
                "")
            (getf o :trials) (getf o :seed))
    (format t "~&~24A ~22A ~7A ~7A ~7A ~7A ~8A ~6A ~6A~%" "scenario" "method" "p50 x" "p95 x"
            "p50 y" "p95 y" "p95 yaw" "touch" "missed")
    (dolist (m methods)
      (let ((all (remove-if-not (lambda (r) (eq (getf r :method) m)) results)))
        (dolist (sc scenarios)
          (let* ((rs (remove-if-not (lambda (r) (eq (getf r :scenario) sc)) all))
                 (s (touch-summary rs)))
            (format t "~&~(~24A~) ~(~22A~) ~7,2F ~7,2F ~7,2F ~7,2F ~8,2F ~6,1F ~6D~%" sc m
                    (getf s :error_mm_p50_x) (getf s :error_mm_p95_x)
                    (getf s :error_mm_p50_y) (getf s :error_mm_p95_y) (getf s :error_yaw_deg_p95)
                    (if rs (/ (reduce #'+ rs :key (lambda (r) (getf r :touches))) (float (length rs) 1d0)) 0d0) (getf s :missed))
            (push (list* :method m :scenario sc s) json)))
        (push (list* :method m :scenario "all" (touch-summary all)) json)))
    (unless (getf o :no-figures)
      (handler-case
          (format t "~&figure: ~A~%"
                  (enough-namestring
                   (plot-touch-residuals results methods (uiop:ensure-directory-pathname (getf o :figures))
                                         :name (format nil "table-4-3-touch-~(~A~)-~(~A~)~:[~;-yaw~]"
                                                       (getf o :sensor) shapes (plusp (getf o :yaw-deg))))))
        (gnuplot-failed (e) (format *error-output* "~&warning: ~A~%" e))))
    (format t "~&thesis, real robot (Table 4.3): (1) without 26-32 / 8-12 mm, with 0-3 / 2-5 mm; (2) without 15-20 / 6-8 mm, with 0-3 / 1-4 mm~%")
    (let ((per-method (remove "all" json :key (lambda (j) (getf j :scenario)) :test-not #'equal)))
      (when (getf o :json)
        (write-json-file (getf o :json)
                         (list :sensor (getf o :sensor) :trials (getf o :trials) :shapes shapes
                               :yaw_deg (getf o :yaw-deg) :seed (getf o :seed)
                               :methods (reverse per-method)
                               :scenarios (reverse (remove "all" json :key (lambda (j) (getf j :scenario)) :test #'equal))
                               :wall_s wall)))
      (reverse per-method))))
