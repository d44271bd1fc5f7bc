;;;; The command-line entry points behind scripts/assemble and
;;;; scripts/experiment: option parsing, tables on stdout, progress on
;;;; stderr, --json numbers, --log JSON-lines traces, figures in results/.

(in-package #:assembly.plans)

(defun %mean (xs) (if xs (/ (reduce #'+ xs) (float (length xs) 1d0)) 0d0))

(defun %results-dir (dir)
  (uiop:ensure-directory-pathname (or dir "results/")))

(defun %safe-figure (thunk)
  "Call THUNK; a missing or failing gnuplot is reported, not fatal."
  (handler-case (let ((png (funcall thunk))) (format t "~&figure: ~A~%" (enough-namestring png)) png)
    (gnuplot-failed (e) (format *error-output* "~&warning: ~A~%" e) nil)))

;;; scripts/assemble

(defparameter +assemble-options+
  '((:seed :integer 1) (:offset-mm :real 25d0) (:no-touch :flag nil) (:json :string nil)
    (:log :string nil) (:sensor ("ideal" "realistic") :ideal)
    (:method ("thesis" "voting" "cop" "spiral") :cop) (:meshes :flag nil))
  "Options of scripts/assemble (--meshes: parts that name an STL mesh are
that mesh's convex hull, in belief and truth; see *SCENE-SHAPES*).")

(defun assemble-main (&optional (args (script-args)))
  "scripts/assemble [--seed N] [--offset-mm X] [--no-touch] [--json FILE]
[--log FILE] [--sensor ideal|realistic] [--method cop|thesis|voting|spiral]:
assemble the airplane once and print a table per step.  Returns true when
every step succeeded."
  (let* ((o (parse-command-line args +assemble-options+))
         (t0 (monotonic-seconds))
         (rows (with-log-file ((getf o :log))
                 (format *error-output* "~&assemble: seed ~D, offset ~,1F mm, ~(~A~) sensor, ~:[no touch~;touch~], ~(~A~)~%"
                         (getf o :seed) (getf o :offset-mm) (getf o :sensor)
                         (not (getf o :no-touch)) (getf o :method))
                 (let ((*scene-shapes* (if (getf o :meshes) :meshes *scene-shapes*)))
                  (assemble-airplane :seed (getf o :seed) :offset-mm (getf o :offset-mm)
                                     :touch (not (getf o :no-touch)) :sensor (getf o :sensor)
                                     :method (getf o :method)))))
         (wall (- (monotonic-seconds) t0)))
    (format t "~&~%Airplane assembly (thesis Fig. 4.2), localisation error ~,1F mm, ~(~A~) sensor~%"
            (getf o :offset-mm) (getf o :sensor))
    (format t "~&~26A ~7A ~6A ~7A ~9A ~7A~%" "step" "success" "pushes" "touches" "error mm" "sim s")
    (dolist (r rows)
      (format t "~&~(~26A~) ~7A ~6D ~7D ~9,2F ~7,2F~%" (getf r :step)
              (if (getf r :success) "yes" "NO") (getf r :pushes) (getf r :touches)
              (getf r :error-mm) (getf r :sim-s)))
    (format t "~&~D of ~D steps succeeded; ~,1F s simulated, ~,1F s wall~%"
            (count-if (lambda (r) (getf r :success)) rows) (length rows)
            (reduce #'+ rows :key (lambda (r) (getf r :sim-s))) wall)
    (when (getf o :json)
      (write-json-file (getf o :json)
                       (list :seed (getf o :seed) :offset_mm (getf o :offset-mm)
                             :touch (not (getf o :no-touch)) :sensor (getf o :sensor)
                             :method (getf o :method) :wall_s wall
                             :steps (mapcar (lambda (r)
                                              (list :step (getf r :step) :success (getf r :success)
                                                    :pushes (getf r :pushes) :touches (getf r :touches)
                                                    :error_mm (getf r :error-mm)
                                                    :sim_s (getf r :sim-s)))
                                            rows))))
    (every (lambda (r) (getf r :success)) rows)))

;;; scripts/experiment push-adjust

(defparameter +push-options+
  '((:trials :integer 100) (:seed :integer 1)
    (:method ("thesis" "voting" "cop" "spiral") :thesis)
    (:sensor ("ideal" "realistic") :ideal) (:scale ("thesis" "airplane") :thesis)
    (:json :string nil) (:log :string nil) (:figures :string "results/")
    (:workers :integer 2) (:no-figures :flag nil) (:physics-rate :integer 1000))
  "Options of scripts/experiment push-adjust (--physics-rate: physics steps
per second of the metre-scale rig, *THESIS-RIG-PHYSICS-RATE*).")

(defun experiment-push-adjust (args)
  (let* ((o (parse-command-line args +push-options+))
         (n (getf o :trials)) (seed (getf o :seed))
         (t0 (monotonic-seconds))
         (trials (with-log-file ((getf o :log))
                   (run-trials n (lambda (i)
                                   (let ((*thesis-rig-physics-rate* (getf o :physics-rate)))
                                     (push-adjust-trial :scale (getf o :scale) :method (getf o :method)
                                                        :sensor (getf o :sensor) :seed (+ seed i))))
                               :label "push-adjust" :workers (getf o :workers))))
         (wall (- (monotonic-seconds) t0))
         (summary (summarise-push-trials trials wall)))
    (format t "~&~%Push-adjust (thesis Table 4.1): ~(~A~) method, ~(~A~) scale, ~(~A~) sensor, ~D trials from seed ~D~@[, ~D Hz physics~]~%"
            (getf o :method) (getf o :scale) (getf o :sensor) n seed
            (and (eq (getf o :scale) :thesis) (getf o :physics-rate)))
    (format t "~&~12A ~8A ~8A ~8A ~8A ~8A ~9A ~9A~%"
            "success" "push avg" "push med" "push min" "push max" "err mm" "wall s" "sim s")
    (format t "~&~5D/~4A ~8,2F ~8D ~8D ~8D ~8,2F ~9,1F ~9,1F~%"
            (getf summary :successes) n (getf summary :pushes_mean) (getf summary :pushes_median)
            (getf summary :pushes_min) (getf summary :pushes_max)
            (%mean (mapcar (lambda (tr) (getf tr :xy-error-mm)) trials)) wall (getf summary :sim_s))
    (dolist (step (remove-duplicates (remove nil (mapcar (lambda (tr) (getf tr :step)) trials))))
      (let* ((mine (remove step trials :key (lambda (tr) (getf tr :step)) :test-not #'eq))
             (ok (remove-if-not (lambda (tr) (getf tr :success)) mine)))
        (format t "~&  ~(~26A~) ~D/~D, pushes avg ~,2F~%" step (length ok) (length mine)
                (%mean (mapcar (lambda (tr) (getf tr :pushes)) ok)))))
    (format t "~&thesis (Gazebo, 100 trials): 98/100, pushes avg 33.7, med 33, min 8, max 68, 5236 s~%")
    (unless (getf o :no-figures)
      (let ((dir (%results-dir (getf o :figures)))
            (tag (format nil "~(~A-~A-~A~)" (getf o :method) (getf o :scale) (getf o :sensor))))
        (%safe-figure (lambda () (plot-offsets-by-pushes trials dir
                                                         :name (format nil "fig-4-3-offsets-~A" tag)
                                                         :title (format nil "Target offsets by pushes (~A)" tag))))
        (let ((longest (reduce (lambda (a b) (if (> (length (getf b :path)) (length (getf a :path))) b a))
                               (remove-if-not (lambda (tr) (getf tr :success)) trials)
                               :initial-value (first trials))))
          (when longest
            (%safe-figure (lambda ()
                            (plot-adjustment-path (getf longest :path)
                                                  (cons (getf longest :dx) (getf longest :dy))
                                                  dir :name (format nil "fig-4-4-path-~A" tag)
                                                  :title (format nil "Adjustment path (~A)" tag))))))))
    (when (getf o :json)
      (write-json-file (getf o :json)
                       (append summary
                               (list :method (getf o :method) :scale (getf o :scale)
                                     :sensor (getf o :sensor) :seed seed
                                     :physics_rate (if (eq (getf o :scale) :thesis)
                                                       (getf o :physics-rate)
                                                       1000)
                                     :offsets (mapcar (lambda (tr) (list :dx (getf tr :dx) :dy (getf tr :dy)
                                                                         :pushes (getf tr :pushes)
                                                                         :success (getf tr :success)))
                                                      trials)))))
    summary))

;;; scripts/experiment classifier

(defparameter +classifier-options+
  '((:scenario :string "all") (:trials :integer 5) (:seed :integer 1)
    (:sensor ("ideal" "realistic") :realistic) (:json :string nil) (:log :string nil)
    (:figures :string "results/") (:workers :integer 2) (:no-figures :flag nil))
  "Options of scripts/experiment classifier.  --trials is per scenario,
direction and magnitude.")

(defun %scenario-list (name)
  (if (string-equal name "all")
      *classifier-scenarios*
      (let ((k (intern (string-upcase name) :keyword)))
        (unless (member k *classifier-scenarios*)
          (error 'bad-command-line :argument name
                                   :reason (format nil "unknown scenario; known: all ~{~(~A~)~^ ~}"
                                                   *classifier-scenarios*)))
        (list k))))

(defun experiment-classifier (args)
  (let* ((o (parse-command-line args +classifier-options+))
         (scenarios (%scenario-list (getf o :scenario)))
         (t0 (monotonic-seconds))
         (results (with-log-file ((getf o :log))
                    (run-classifier-trials scenarios :trials (getf o :trials) :seed (getf o :seed)
                                                     :sensor (getf o :sensor)
                                                     :workers (getf o :workers))))
         (wall (- (monotonic-seconds) t0))
         (summary (classifier-summary results)))
    (format t "~&~%Classifier accuracy (thesis Table 4.2), ~(~A~) sensor, ~D pushes per offset, seeds from ~D~%"
            (getf o :sensor) (getf o :trials) (getf o :seed))
    (print-classifier-table summary)
    (unless (getf o :no-figures)
      (dolist (f (classifier-figures summary results (%results-dir (getf o :figures))))
        (format t "~&figure: ~A~%" (enough-namestring f))))
    (when (getf o :json)
      (write-json-file (getf o :json)
                       (classifier-json summary :sensor (getf o :sensor) :trials (getf o :trials)
                                                :seed (getf o :seed) :wall wall)))
    (list :heuristic (%accuracy (getf summary :airplane) :heuristic)
          :cop (%accuracy (getf summary :airplane) :cop)
          :probe (%accuracy (getf summary :airplane) :probe))))

;;; scripts/experiment touch (src/plans/touch-experiment.lisp)

(defun experiment-touch (args) (run-touch-experiment args))

(defun experiment-main (&optional (args (script-args)))
  "scripts/experiment push-adjust|classifier|touch [options]: run one of the
thesis' experiments (see +PUSH-OPTIONS+, +CLASSIFIER-OPTIONS+,
+TOUCH-OPTIONS+)."
  (let ((which (first args)))
    (cond ((equal which "push-adjust") (experiment-push-adjust (rest args)))
          ((equal which "classifier") (experiment-classifier (rest args)))
          ((equal which "touch") (experiment-touch (rest args)))
          (t (error 'bad-command-line :argument which
                                      :reason "expected push-adjust, classifier or touch")))))

(defun run-script (function)
  "Run the script entry FUNCTION, exit 0 on a true value, 1 on NIL, 2 with
a message on a bad command line or another error."
  (handler-case (let ((ok (funcall function)))
                  (finish-output) (finish-output *error-output*)
                  (sb-ext:exit :code (if ok 0 1) :abort t))
    (bad-command-line (e) (format *error-output* "~&~A~%" e) (finish-output *error-output*)
      (sb-ext:exit :code 2 :abort t))
    (error (e) (format *error-output* "~&error: ~A~%" e) (finish-output *error-output*)
      (sb-ext:exit :code 2 :abort t))))
