;;;; Tests of the belief state: objects, attachment chains, world copies,
;;;; snapshots, use after destroy, bad input, and contact-point estimation
;;;; against analytic truth (thesis §3.3.1).

(defpackage #:assembly.tests.belief
  (:use #:cl #:assembly.belief)
  (:local-nicknames (#:tf #:assembly.transforms))
  (:import-from #:assembly.tests #:approx= #:with-timeout-and-leak-check))

(in-package #:assembly.tests.belief)

(fiveam:def-suite belief :in assembly.tests:all
  :description "Belief state and contact-point estimation.")
(fiveam:in-suite belief)

(defun v (x y z) (tf:make-3d-vector x y z))
(defun p (x y z &optional (yaw 0d0))
  (tf:make-pose (v x y z) (tf:rpy->quaternion 0 0 yaw)))
(defun pose-near (a b &optional (tol 1d-9))
  (tf:pose= a b tol tol))
(defun nan () (sb-kernel:make-double-float -524288 0))

(defmacro with-fresh-belief ((var) &body body)
  `(with-belief-state (,var :name "test") ,@body))

;;; Objects.

(fiveam:test objects.add-read-remove
  (with-fresh-belief (b)
    (add-object :board :board '(:box 0.6 0.4 0.02) (p 0.5 0 0.01))
    (add-object :holder-1 :holder '(:box 0.05 0.05 0.04) (p 0.4 0.1 0.04) :holder :board)
    (add-object :holder-2 :holder '(:box 0.05 0.05 0.04) (p 0.6 0.1 0.04) :holder :board)
    (fiveam:is (equal '(:board :holder-1 :holder-2) (object-names)))
    (fiveam:is (equal '(:holder-1 :holder-2) (objects-of-type :holder)))
    (fiveam:is (eq :board (object-holder :holder-1)))
    (fiveam:is (eq :loose (object-attachment-kind :holder-1)))
    (fiveam:is (pose-near (p 0.4 0.1 0.04) (object-pose :holder-1)))
    (multiple-value-bind (lo hi) (object-aabb :board)
      (fiveam:is (approx= 0.2d0 (tf:x lo) 3d-3))
      (fiveam:is (approx= 0.8d0 (tf:x hi) 3d-3))
      (fiveam:is (approx= 0.02d0 (tf:z hi) 3d-3)))
    (remove-object :board)
    (fiveam:is (equal '(:holder-1 :holder-2) (object-names)))
    (fiveam:is (null (object-holder :holder-1)))
    (fiveam:is (not (object-exists-p :board)))))

(fiveam:test objects.typed-errors
  (with-fresh-belief (b)
    (add-object :a :box '(:box 0.1 0.1 0.1) (p 0 0 0))
    (fiveam:signals duplicate-object (add-object :a :box '(:box 0.1 0.1 0.1) (p 0 0 0)))
    (fiveam:signals unknown-object (object-pose :nope))
    (fiveam:signals unknown-object (add-object :b :box '(:box 0.1 0.1 0.1) (p 0 0 0) :holder :nope))
    (fiveam:signals invalid-shape (add-object :c :box '(:box 0.1 -1 0.1) (p 0 0 0)))
    (fiveam:signals invalid-shape (add-object :c :box '(:blob 1) (p 0 0 0)))
    (fiveam:signals invalid-shape (add-object :c :hull '(:hull (0 0 0) (1 0 0) (0 1 0) (1 1 0)) (p 0 0 0)))
    (fiveam:signals invalid-shape (add-object :c :box '(:compound (1 (:box 1 1 1))) (p 0 0 0)))
    (fiveam:signals assembly.core:invalid-argument (add-object "c" :box '(:box 1 1 1) (p 0 0 0)))
    ;; nothing of the failed calls was added
    (fiveam:is (equal '(:a) (object-names)))))

(fiveam:test objects.nan-input-rejected
  (with-fresh-belief (b)
    (add-object :a :box '(:box 0.1 0.1 0.1) (p 0 0 0))
    (add-object :t :box '(:box 0.1 0.1 0.1) (p 0.2 0 0))
    (fiveam:signals assembly.core:non-finite-value
      (add-object :c :box (list :box (nan) 0.1 0.1) (p 0 0 0)))
    (fiveam:signals assembly.core:non-finite-value
      (add-object :c :hull (list :hull (list 0 0 0) (list 1 0 0) (list 0 1 0) (list 0 0 (nan))) (p 0 0 0)))
    (fiveam:signals assembly.core:non-finite-value
      (exact-contact-point :a :t :+x :retract (nan)))
    (fiveam:signals assembly.core:non-finite-value
      (pseudo-raycast-contact-point :a :t :+x :step (nan)))
    (fiveam:signals assembly.core:invalid-argument
      (exact-contact-point :a :t (v 0 0 0)))
    (fiveam:is (equal '(:a :t) (object-names)))
    (fiveam:is (pose-near (p 0 0 0) (object-pose :a)))))

(fiveam:test objects.use-after-destroy
  (let ((b (make-belief-state)))
    (add-object :a :box '(:box 0.1 0.1 0.1) (p 0 0 0) :belief b)
    (fiveam:is (belief-state-alive-p b))
    (destroy-belief-state b)
    (fiveam:is (not (belief-state-alive-p b)))
    (fiveam:signals belief-state-destroyed (object-pose :a :belief b))
    (fiveam:signals belief-state-destroyed (object-names :belief b))
    (fiveam:signals belief-state-destroyed (setf (object-pose :a :belief b) (p 1 0 0)))
    (fiveam:signals belief-state-destroyed (copy-world :belief b))
    (fiveam:signals belief-state-destroyed (exact-contact-point :a :a :+x :belief b))
    (fiveam:finishes (destroy-belief-state b))))

;;; Attachments.

(defun build-board (b)
  (add-object :board :board '(:box 0.6 0.4 0.02) (p 0.5 0 0.01) :belief b)
  (add-object :holder :holder '(:box 0.05 0.05 0.04) (p 0.4 0.1 0.04 0.3)
              :holder :board :attachment :rigid :belief b)
  (add-object :part :chassis '(:box 0.1 0.03 0.03) (p 0.4 0.1 0.08 0.3)
              :holder :holder :belief b)
  (add-object :gripper :gripper '(:box 0.02 0.08 0.02) (p 0 0 0.5) :belief b))

(fiveam:test attachments.board-moves-holders-and-parts
  (with-fresh-belief (b)
    (build-board b)
    (let ((holder0 (object-pose :holder)) (part0 (object-pose :part))
          (gripper0 (object-pose :gripper))
          (motion (tf:make-transform (v 0.1 -0.05 0) (tf:rpy->quaternion 0 0 0.2))))
      (move-object :board motion)
      (fiveam:is (pose-near (tf:transform-pose motion holder0) (object-pose :holder) 1d-12))
      (fiveam:is (pose-near (tf:transform-pose motion part0) (object-pose :part) 1d-12))
      (fiveam:is (pose-near gripper0 (object-pose :gripper)))
      (fiveam:is (equal '(:holder :part) (attached-objects :board))))))

(fiveam:test attachments.rigid-child-moved-keeps-chain
  (with-fresh-belief (b)
    (build-board b)
    (let ((board0 (object-pose :board)) (part0 (object-pose :part)))
      ;; a touch corrects the holder: the part on it follows, the board does not
      (move-object :holder (v 0.01 0 0))
      (fiveam:is (pose-near board0 (object-pose :board)))
      (fiveam:is (pose-near (tf:translate-pose part0 :x 0.01) (object-pose :part) 1d-12))
      (fiveam:is (eq :board (object-holder :holder)))
      ;; and the holder still follows the board with its corrected offset
      (let ((h1 (object-pose :holder)))
        (move-object :board (v 0 0.2 0))
        (fiveam:is (pose-near (tf:translate-pose h1 :y 0.2) (object-pose :holder) 1d-12))))))

(fiveam:test attachments.picking-detaches-loose-part
  (with-fresh-belief (b)
    (build-board b)
    (let ((holder0 (object-pose :holder)))
      (setf (object-pose :part) (p 0.4 0.1 0.3))
      (fiveam:is (null (object-holder :part)))
      (fiveam:is (pose-near holder0 (object-pose :holder)))
      (move-object :board (v 0.1 0 0))
      (fiveam:is (pose-near (p 0.4 0.1 0.3) (object-pose :part))))))

(fiveam:test attachments.gripper-carries-part
  (with-fresh-belief (b)
    (build-board b)
    (attach-object :part :gripper)           ; grasp: re-attached from the holder
    (fiveam:is (eq :gripper (object-holder :part)))
    (fiveam:is (not (member :part (object-children :holder))))
    (let ((part0 (object-pose :part)) (holder0 (object-pose :holder)))
      (move-object :gripper (v 0 0 0.1))
      (fiveam:is (pose-near (tf:translate-pose part0 :z 0.1) (object-pose :part) 1d-12))
      (fiveam:is (pose-near holder0 (object-pose :holder))))
    (detach-object :part)
    (move-object :gripper (v 0 0 0.1))
    (fiveam:is (null (object-holder :part)))
    (fiveam:signals attachment-cycle (attach-object :board :holder))
    (fiveam:signals attachment-cycle (attach-object :board :board))
    (attach-object :holder :part)
    (fiveam:signals attachment-cycle (attach-object :part :holder))
    (fiveam:is (eq :part (object-holder :holder)))))

;;; Copies and snapshots.

(fiveam:test copies.copy-is-independent
  (with-fresh-belief (b)
    (build-board b)
    (let* ((names (object-names))
           (before (mapcar #'object-pose names))
           (copy (copy-world)))
      (unwind-protect
           (progn
             (fiveam:is (equal names (object-names :belief copy)))
             (loop for n in names
                   do (fiveam:is (pose-near (object-pose n) (object-pose n :belief copy)))
                      (fiveam:is (eq (object-holder n) (object-holder n :belief copy))))
             ;; change the copy every way we can
             (move-object :board (v 1 0 0) :belief copy)
             (setf (object-pose :gripper :belief copy) (p 5 5 5))
             (attach-object :gripper :holder :belief copy)
             (remove-object :part :belief copy)
             (add-object :extra :box '(:box 0.1 0.1 0.1) (p 0 0 0) :belief copy)
             ;; the original is untouched, pose by pose
             (fiveam:is (equal names (object-names)))
             (loop for n in names for pose in before
                   do (fiveam:is (pose-near pose (object-pose n)) "~S moved in the original" n))
             (fiveam:is (null (object-holder :gripper)))
             ;; the copy's bodies are its own: a query in the copy sees the moved board
             (fiveam:is (> (tf:x (nth-value 1 (object-aabb :board :belief copy))) 1.7d0))
             (fiveam:is (< (tf:x (nth-value 1 (object-aabb :board))) 0.81d0)))
        (destroy-belief-state copy))
      ;; destroying the copy left the original alive
      (fiveam:is (pose-near (first before) (object-pose :board))))))

(fiveam:test copies.save-and-restore
  (with-fresh-belief (b)
    (build-board b)
    (let* ((state (save-world-state))
           (names (object-names))
           (before (mapcar #'object-pose names)))
      (move-object :board (v 0.3 0 0))
      (attach-object :part :gripper)
      (remove-object :holder)
      (add-object :new :box '(:box 0.1 0.1 0.1) (p 0 0 0))
      (restore-world-state state)
      (fiveam:is (equal names (object-names)))
      (loop for n in names for pose in before
            do (fiveam:is (pose-near pose (object-pose n)) "~S not restored" n))
      (fiveam:is (eq :holder (object-holder :part)))
      (fiveam:is (eq :board (object-holder :holder)))
      ;; the restored bodies are live: the chain works and AABBs follow
      (move-object :board (v 0.1 0 0))
      (fiveam:is (pose-near (tf:translate-pose (second before) :x 0.1) (object-pose :holder) 1d-12))
      (multiple-value-bind (lo hi) (object-aabb :holder)
        (fiveam:is (< (tf:x lo) 0.5d0 (tf:x hi)))))))

;;; Contact points against analytic truth.
;;;
;;; Each case is built in a canonical frame approaching along +x: the moving
;;; object's leading point is G metres before the target surface, which lies
;;; on the plane x = F.  The whole scene is then turned about z by YAW, which
;;; makes the approach +x, +y, -x or -y; the true travel stays G and the true
;;; contact point p satisfies p·u = F.

(defparameter *octahedron*
  '(:hull (0.02 0 0) (-0.02 0 0) (0 0.02 0) (0 -0.02 0) (0 0 0.02) (0 0 -0.02)))

(defun cube-hull (s)
  (let ((h (/ s 2)))
    (cons :hull (loop for x in (list (- h) h) append
                  (loop for y in (list (- h) h) append
                    (loop for z in (list (- h) h) collect (list x y z)))))))

(defparameter *u-shape*
  (list :compound
        (list (p 0 0 0) '(:box 0.02 0.1 0.06))
        (list (p -0.05 0.04 0) '(:box 0.08 0.02 0.06))
        (list (p -0.05 -0.04 0) '(:box 0.08 0.02 0.06))))

(defun canonical-case (kind g)
  "(values TARGET-SHAPE TARGET-POSE MOVING-SHAPE MOVING-POSE F) for KIND, canonical +x."
  (ecase kind
    (:box-box (values '(:box 0.1 0.1 0.1) (p 0.2 0 0.05)
                      '(:box 0.04 0.04 0.04) (p (- 0.15 0.02 g) 0.01 0.05) 0.15d0))
    (:hull-box (values '(:box 0.1 0.1 0.1) (p 0.2 0 0.05)
                       *octahedron* (p (- 0.15 0.02 g) 0.01 0.05) 0.15d0))
    (:hull-hull (values (cube-hull 0.1) (p 0.2 0 0.05)
                        *octahedron* (p (- 0.15 0.02 g) 0.01 0.005) 0.15d0))
    (:tilted-moving
     (let ((e (* 0.02d0 (+ (cos 0.4d0) (sin 0.4d0)))))
       (values '(:box 0.1 0.1 0.1) (p 0.2 0 0.05)
               '(:box 0.04 0.04 0.04) (p (- 0.15 e g) 0.01 0.05 0.4d0) 0.15d0)))
    (:tilted-target
     (let ((f (- 0.2d0 (/ 0.05d0 (cos 0.3d0)))))
       (values '(:box 0.1 0.1 0.1) (p 0.2 0 0.05 0.3d0)
               *octahedron* (p (- f 0.02 g) 0 0.05) f)))
    (:compound (values *u-shape* (p 0.2 0 0.05)
                       '(:box 0.02 0.02 0.02) (p (- 0.19 0.01 g) 0 0.05) 0.19d0))))

(defun turn (pose yaw)
  (tf:transform-pose (tf:make-transform (v 0 0 0) (tf:rpy->quaternion 0 0 yaw)) pose))

(defparameter *directions* `((:+x 0d0) (:+y ,(/ pi 2)) (:-x ,pi) (:-y ,(- (/ pi 2)))))

(defun call-with-case (kind direction g fn)
  "Build the case KIND turned to DIRECTION in a fresh belief state; call FN with
the unit direction and F."
  (let ((yaw (second (assoc direction *directions*))))
    (multiple-value-bind (tshape tpose mshape mpose f) (canonical-case kind g)
      (with-fresh-belief (b)
        (add-object :target :target tshape (turn tpose yaw))
        (add-object :moving :held mshape (turn mpose yaw))
        (funcall fn (v (cos yaw) (sin yaw) 0) f)))))

(defparameter *kinds* '(:box-box :hull-box :hull-hull :tilted-moving :tilted-target :compound))

(fiveam:test contact.exact-matches-analytic-truth
  (dolist (kind *kinds*)
    (dolist (dir '(:+x :+y :-x :-y))
      (dolist (g '(0.0123d0 -0.0071d0))
        (call-with-case kind dir g
          (lambda (u f)
            (multiple-value-bind (point travel queries) (exact-contact-point :moving :target dir)
              (fiveam:is (approx= g travel 5d-5) "~S ~S g=~,4F: travel ~,6F" kind dir g travel)
              (fiveam:is (approx= f (tf:v-dot point u) 5d-5)
                         "~S ~S: contact point ~S off the plane ~,4F" kind dir point f)
              (fiveam:is (<= 1 queries 20) "~S ~S took ~D queries" kind dir queries))))))))

(fiveam:test contact.pseudo-raycast-shows-millimetre-bias
  ;; Convex pairs: Bullet reports manifold points before the surfaces meet
  ;; (margins and the contact-breaking threshold), so contact is found early
  ;; by a millimetre or two.  Compound targets: Bullet only looks at children
  ;; whose bounding boxes overlap, so contact is found up to one step late.
  ;; Either way the exact method is closer to the truth.
  (dolist (kind '(:box-box :hull-box :tilted-moving :tilted-target :compound))
    (dolist (dir '(:+x :+y :-x :-y))
      (call-with-case kind dir 0.0123d0
        (lambda (u f)
          (declare (ignore u f))
          (multiple-value-bind (point travel queries)
              (pseudo-raycast-contact-point :moving :target dir)
            (declare (ignore point))
            (let ((bias (- 0.0123d0 travel)))
              (ecase kind
                ((:box-box :tilted-moving :hull-box) ; about a millimetre early (thesis: 1.0-1.7 mm)
                 (fiveam:is (<= 0.8d-3 bias 2.0d-3) "~S ~S bias ~,2F mm" kind dir (* 1d3 bias)))
                (:tilted-target             ; tilted hull margins lie outside: earlier still
                 (fiveam:is (<= 1.5d-3 bias 4.0d-3) "~S ~S bias ~,2F mm" kind dir (* 1d3 bias)))
                (:compound                  ; only overlapping child AABBs: late
                 (fiveam:is (<= -1.0d-3 bias -0.1d-3) "~S ~S bias ~,2F mm" kind dir (* 1d3 bias)))))
            (fiveam:is (> queries 30))
            (multiple-value-bind (p2 t2 q2) (exact-contact-point :moving :target dir)
              (declare (ignore p2))
              (fiveam:is (< (* 20 (abs (- 0.0123d0 t2))) (abs (- 0.0123d0 travel))))
              (fiveam:is (< q2 queries)))))))))

(fiveam:test contact.pseudo-raycast-leaves-belief-unchanged
  (call-with-case :box-box :+x 0.01d0
    (lambda (u f)
      (declare (ignore u f))
      (let ((names (object-names)) (poses (mapcar #'object-pose (object-names))))
        (pseudo-raycast-contact-point :moving :target :+x)
        (exact-contact-point :moving :target :+x)
        (fiveam:is (equal names (object-names)))
        (fiveam:is (every #'pose-near poses (mapcar #'object-pose names)))))))

(fiveam:test contact.offset-too-big-outside-window
  (call-with-case :box-box :+y 0.045d0
    (lambda (u f)
      (declare (ignore u f))
      (dolist (fn (list #'exact-contact-point #'pseudo-raycast-contact-point))
        (let ((c (handler-case (progn (funcall fn :moving :target :+y) nil)
                   (offset-too-big (c) c))))
          (fiveam:is (typep c 'offset-too-big))
          (fiveam:is (typep c 'assembly.core:plan-failure))
          (fiveam:is (not (typep c 'error)))
          (fiveam:is (eq :no-contact (offset-too-big-reason c))))))))

(fiveam:test contact.overlap-at-window-start
  (call-with-case :box-box :-x -0.045d0
    (lambda (u f)
      (declare (ignore u f))
      (let ((c (handler-case (progn (exact-contact-point :moving :target :-x) nil)
                 (offset-too-big (c) c))))
        (fiveam:is (eq :overlapping-at-start (and c (offset-too-big-reason c)))))
      ;; the thesis' method reports contact at its first step
      (fiveam:is (approx= -0.03d0 (nth-value 1 (pseudo-raycast-contact-point :moving :target :-x))
                          1d-12)))))

(fiveam:test contact.fingertip-shape-at-pose
  (with-fresh-belief (b)
    (add-object :holder :holder *u-shape* (p 0.2 0 0.05))
    (let ((tip '(:box 0.01 0.01 0.01)))
      (multiple-value-bind (point travel) (exact-contact-point tip :holder :+x
                                                               :pose (p 0.17 0 0.05))
        (fiveam:is (approx= 0.015d0 travel 5d-5))
        (fiveam:is (approx= 0.19d0 (tf:x point) 5d-5)))
      (multiple-value-bind (point travel) (pseudo-raycast-contact-point tip :holder :+x
                                                                        :pose (p 0.17 0 0.05))
        (declare (ignore point))
        (fiveam:is (approx= 0.015d0 travel 1.01d-3)))
      (fiveam:is (equal '(:holder) (object-names))))))

;;; Designator predicates.

(fiveam:test predicates.object-designator-resolves-through-belief
  (with-fresh-belief (b)
    (add-object :board :board '(:box 0.6 0.4 0.02) (p 0.5 0 0.01))
    (add-object :holder :holder '(:box 0.05 0.05 0.04) (p 0.4 0.1 0.04) :holder :board)
    (let ((r (assembly.designators:reference (assembly.designators:an object (name :holder)))))
      (fiveam:is (eq :holder (getf r :name)))
      (fiveam:is (eq :holder (getf r :type)))
      (fiveam:is (pose-near (p 0.4 0.1 0.04) (getf r :pose))))
    (move-object :board (v 0.1 0 0))
    (let ((r (assembly.designators:reference (assembly.designators:an object (type :holder)))))
      (fiveam:is (pose-near (p 0.5 0.1 0.04) (getf r :pose) 1d-6)))))
