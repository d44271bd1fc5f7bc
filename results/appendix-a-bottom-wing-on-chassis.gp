set terminal png size 1000,520
set output 'appendix-a-bottom-wing-on-chassis.png'
set multiplot layout 2,2 title 'Contact wrench, bottom-wing-on-chassis'
set grid; set xlabel 'time since contact (s)'
set title '+x-off'; plot 'appendix-a-bottom-wing-on-chassis.dat' index 0 using 1:2 w l t 'Fx', '' index 0 using 1:3 w l t 'Fy', '' index 0 using 1:4 w l t 'Fz', '' index 0 using 1:($5*100) w l t 'Tx x100', '' index 0 using 1:($6*100) w l t 'Ty x100'
set title '-x-off'; plot 'appendix-a-bottom-wing-on-chassis.dat' index 1 using 1:2 w l t 'Fx', '' index 1 using 1:3 w l t 'Fy', '' index 1 using 1:4 w l t 'Fz', '' index 1 using 1:($5*100) w l t 'Tx x100', '' index 1 using 1:($6*100) w l t 'Ty x100'
set title '+y-off'; plot 'appendix-a-bottom-wing-on-chassis.dat' index 2 using 1:2 w l t 'Fx', '' index 2 using 1:3 w l t 'Fy', '' index 2 using 1:4 w l t 'Fz', '' index 2 using 1:($5*100) w l t 'Tx x100', '' index 2 using 1:($6*100) w l t 'Ty x100'
set title '-y-off'; plot 'appendix-a-bottom-wing-on-chassis.dat' index 3 using 1:2 w l t 'Fx', '' index 3 using 1:3 w l t 'Fy', '' index 3 using 1:4 w l t 'Fz', '' index 3 using 1:($5*100) w l t 'Tx x100', '' index 3 using 1:($6*100) w l t 'Ty x100'
unset multiplot
