;;;; The Battat toy airplane scene (thesis Fig. 4.1, 4.2) as data.
;;;;
;;;; Units: metres and radians; the world frame is :map, z up, the board's top
;;;; face at z = 0.  Poses are (:xyz (x y z) :rpy (roll pitch yaw)).  Shapes
;;;; follow the belief layer's shape descriptions, with compound children as
;;;; ((:xyz … :rpy …) SHAPE).  Parts are compounds of boxes and cylinders
;;;; sized like the YCB 072 parts; :mesh names the real STL (relative to the
;;;; checkout) for optional loading instead of the compound (*SCENE-SHAPES*
;;;; :meshes: the mesh's convex hull, its bounding box's bottom centre at
;;;; the part frame).  The YCB files: 072-a is the whole assembled airplane
;;;; (255 x 263 x 183 mm), 072-b a curved body shell (120 x 182 x 59 mm,
;;;; standing in for the chassis), 072-c/-d/-e three spool-shaped pieces of
;;;; 31 x 31 x 66 mm (072-c standing in for the bolt).  The meshes have none
;;;; of the compounds' sockets, so steps with them cannot seat.
;;;;
;;;; Every assembly move ends with a downward push (thesis §5.2).  Each held
;;;; part has a downward-open socket (or a hole) that fits over a pin of its
;;;; target with the radial :clearance given per step: the thesis' reverse
;;;; peg-in-hole; the bolt is an ordinary peg-in-hole (:contact-sign -1).
;;;; Holders sit on the board in 90° steps (thesis §3.3: no orientation
;;;; estimation needed).

(:scene :airplane
 :board (:name :board :type :board
         :shape (:box 0.6 0.5 0.02)
         :pose (:xyz (0.0 0.0 -0.01) :rpy (0 0 0)))
 :holders
 ((:name :horizontal-holder :type :holder :yaw-steps 0
   ;; a base block with the pedestal the chassis' socket goes over (5 mm
   ;; shorter than the socket, so a seated chassis rests on its walls)
   :shape (:compound
           ((:xyz (0 0 0.02) :rpy (0 0 0)) (:box 0.06 0.05 0.04))
           ((:xyz (0 0 0.0525) :rpy (0 0 0)) (:box 0.016 0.016 0.025)))
   :pose (:xyz (0.05 0.0 0.0) :rpy (0 0 0)))
  (:name :chassis-holder :type :holder :yaw-steps 1
   :shape (:box 0.06 0.04 0.02)
   :pose (:xyz (-0.15 0.15 0.01) :rpy (0 0 1.5707963267948966)))
  (:name :wing-holder :type :holder :yaw-steps 0
   :shape (:box 0.06 0.06 0.02)
   :pose (:xyz (-0.15 -0.05 0.01) :rpy (0 0 0)))
  (:name :body-holder :type :holder :yaw-steps 2
   :shape (:box 0.12 0.05 0.02)
   :pose (:xyz (-0.15 -0.18 0.01) :rpy (0 0 3.141592653589793)))
  (:name :upper-holder :type :holder :yaw-steps 2
   :shape (:box 0.12 0.05 0.02)
   :pose (:xyz (0.05 -0.18 0.01) :rpy (0 0 3.141592653589793)))
  (:name :vertical-holder :type :holder :yaw-steps 3
   :shape (:box 0.04 0.04 0.08)
   :pose (:xyz (0.2 0.18 0.04) :rpy (0 0 -1.5707963267948966))))
 :parts
 ;; Part shapes are lists of features, expanded into compound children by
 ;; src/plans/airplane.lisp (bottoms at the z given, x-y centred):
 ;;   (:block (x y z) (sx sy sz))         a box
 ;;   (:pin (x y z) radius height)        a vertical cylinder
 ;;   (:socket (x y z) cavity wall height)  four walls round a square cavity
 ;;   (:plate-with-hole (x y z) (sx sy thickness) hole (hx hy))
 ;;                                       a plate with a square hole at (hx hy)
 ((:name :rear-wing :type :rear-wing :holder :board
   ;; 30 x 100 x 6 mm with a 12 mm hole (4.5 mm ahead of the centre) for the
   ;; chassis' rear pin (2 mm per side) and, 12 mm behind the hole, the pin
   ;; the underbody's rear socket goes over (Fig. 4.2 step 3)
   :features ((:plate-with-hole (0 0 0) (0.03 0.1 0.006) 0.012 (0.0045 0))
              (:pin (-0.0075 0 0.006) 0.004 0.014))
   ;; grasped from above at its pin's top, like the bolt
   :grasp (:xyz (-0.0075 0 0.02) :rpy (3.141592653589793 0 0))
   :pose (:xyz (0.2 -0.15 0.0) :rpy (0 0 1.5707963267948966)))
  (:name :chassis :type :chassis :holder :chassis-holder
   :mesh "data/ycb/072-b_toy_airplane.stl"
   ;; frame: the socket's open bottom centre.  Cavity 20 mm over the 16 mm
   ;; pedestal (2 mm per side), a deck above, the wing pin 40 mm ahead.
   :features ((:socket (0 0 0) 0.02 0.004 0.03)
              (:block (0.03 0 0.03) (0.16 0.03 0.008))
              (:block (-0.032 0 0.01) (0.036 0.03 0.02))
              (:block (0.062 0 0.01) (0.096 0.03 0.02))
              (:pin (0.04 0 0.038) 0.004 0.0055)
              ;; the rear-wing's pin, 60 mm behind the wing pin
              (:pin (-0.02 0 0.038) 0.004 0.0055))
   ;; grasped across the deck (fingers closing along y): fingers closing
   ;; along x, opened 8 cm, put the +x fingertip on the wing pin, which
   ;; pushed the compliant hand 3 mm aside as it grasped, so the part sat
   ;; 3 mm off in the hand and the socket wall landed on the pedestal top
   :grasp (:xyz (0.0 0 0.038) :rpy (3.141592653589793 0 1.5707963267948966))
   :pose (:xyz (-0.15 0.15 0.02) :rpy (0 0 1.5707963267948966)))
  (:name :bottom-wing :type :bottom-wing :holder :wing-holder
   ;; 50 x 180 x 6 mm with a 12 mm hole for the chassis pin (2 mm per side)
   ;; and its own pin for the underbody 12.5 mm behind the hole
   :features ((:plate-with-hole (0 0 0) (0.05 0.18 0.006) 0.012 (0 0))
              (:pin (-0.0125 0 0.006) 0.004 0.014))
   ;; grasped at the wing's tip with a horizontal gripper (thesis Fig. 4.2)
   :grasp (:xyz (0 0.08 0.003) :rpy (1.5707963267948966 0 0))
   :pose (:xyz (-0.15 -0.05 0.02) :rpy (0 0 0)))
  (:name :underbody :type :underbody :holder :body-holder
   ;; a shell 120 x 36 mm with a socket over the bottom-wing pin (frame
   ;; origin), a second socket 59.5 mm behind over the rear-wing's pin, and
   ;; a top pin for the upper-body
   :features ((:socket (0 0 0) 0.012 0.004 0.016)
              (:socket (-0.0595 0 0) 0.012 0.004 0.016)
              (:block (-0.03 0 0.016) (0.12 0.036 0.008))
              ;; a closed underside round the sockets: off the pins, the
              ;; part rests on a pin's top instead of sitting flat
              (:block (-0.07975 0 0.004) (0.0205 0.036 0.012))
              (:block (-0.02975 0 0.004) (0.0395 0.036 0.012))
              (:block (-0.0595 0.014 0.004) (0.02 0.008 0.012))
              (:block (-0.0595 -0.014 0.004) (0.02 0.008 0.012))
              (:block (0.02 0 0.004) (0.02 0.036 0.012))
              (:block (0 0.014 0.004) (0.02 0.008 0.012))
              (:block (0 -0.014 0.004) (0.02 0.008 0.012))
              (:pin (-0.03 0 0.024) 0.004 0.016))
   :grasp (:xyz (0.0 0.0 0.024) :rpy (3.141592653589793 0 0))
   :pose (:xyz (-0.15 -0.18 0.02) :rpy (0 0 3.141592653589793)))
  (:name :upper-body :type :upper-body :holder :upper-holder
   ;; a cap with a socket over the underbody pin (frame origin) and a 12 mm
   ;; bolt hole through its rear block, 45 mm behind
   :features ((:socket (0 0 0) 0.012 0.004 0.02)
              (:block (0.01 0 0.02) (0.09 0.036 0.008))
              (:block (0.0325 0 0.006) (0.045 0.036 0.014))
              (:block (-0.02 0 0.006) (0.02 0.036 0.014))
              (:block (0 0.014 0.006) (0.02 0.008 0.014))
              (:block (0 -0.014 0.006) (0.02 0.008 0.014))
              (:plate-with-hole (-0.045 0 0) (0.03 0.036 0.028) 0.012 (0 0)))
   :grasp (:xyz (0.0 0 0.028) :rpy (3.141592653589793 0 0))
   :pose (:xyz (0.05 -0.18 0.02) :rpy (0 0 3.141592653589793)))
  (:name :bolt :type :bolt :holder :vertical-holder
   :mesh "data/ycb/072-c_toy_airplane.stl"
   ;; 8 mm across (2 mm per side in the 12 mm hole), 26 mm long, with a head
   :features ((:pin (0 0 0) 0.004 0.026)
              (:pin (0 0 0.026) 0.008 0.01))
   :grasp (:xyz (0 0 0.036) :rpy (3.141592653589793 0 0))
   :pose (:xyz (0.2 0.18 0.08) :rpy (0 0 -1.5707963267948966))))
 ;; The five steps of Fig. 4.2, with the rear-wing put on the chassis before
 ;; step 3 (whose underbody goes over its pin).  :goal is the held part's frame when seated,
 ;; relative to the target's frame; :touch lists the (object direction
 ;; approach-offset) touches made before the step (thesis §4.2.2: two
 ;; perpendicular sides); :lift is how high above the goal the push starts.
 :steps
 ((:name :chassis-on-holder :held :chassis :target :horizontal-holder
   ;; socket bottom on the holder's base (pedestal top at 0.07)
   :goal (:xyz (0 0 0.04) :rpy (0 0 0)) :clearance 0.002 :contact-sign 1
   :lift 0.045 :seat-depth 0.02
   :touch ((:+x :horizontal-holder) (:+y :horizontal-holder)))
  (:name :bottom-wing-on-chassis :held :bottom-wing :target :chassis
   ;; hole over the chassis pin, wing on the deck
   :goal (:xyz (0.04 0 0.038) :rpy (0 0 0)) :clearance 0.002 :contact-sign 1
   :lift 0.03 :seat-depth 0.015
   :touch ((:+x :chassis) (:+y :chassis)))
  (:name :rear-wing-on-chassis :held :rear-wing :target :chassis
   ;; hole over the chassis' rear pin, the plate on the deck behind the
   ;; bottom-wing (not a step of its own in Fig. 4.2, whose step 3 needs
   ;; the rear-wing in place)
   :goal (:xyz (-0.0245 0 0.038) :rpy (0 0 0)) :clearance 0.002 :contact-sign 1
   :lift 0.03 :seat-depth 0.0055
   :touch ((:+x :chassis) (:-y :chassis)))
  (:name :underbody-on-bottom-wing :held :underbody :target :bottom-wing
   ;; front socket over the wing pin, rear socket over the rear-wing's pin
   :goal (:xyz (-0.0125 0 0.006) :rpy (0 0 0)) :clearance 0.002 :contact-sign 1
   :lift 0.03 :seat-depth 0.012
   :touch ((:+x :bottom-wing) (:-y :bottom-wing)))
  (:name :upper-body-on-underbody :held :upper-body :target :underbody
   :goal (:xyz (-0.03 0 0.024) :rpy (0 0 0)) :clearance 0.002 :contact-sign 1
   :lift 0.03 :seat-depth 0.015
   :touch ((:+x :underbody) (:+y :underbody)))
  (:name :bolt-through-rear :held :bolt :target :upper-body
   ;; the bolt into the rear hole, head on the block
   :goal (:xyz (-0.045 0 0.002) :rpy (0 0 0)) :clearance 0.002 :contact-sign -1
   :lift 0.03 :seat-depth 0.02
   :touch ((:+x :upper-body) (:+y :upper-body)))))
