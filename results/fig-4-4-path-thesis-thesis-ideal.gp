set terminal png size 800,800
set output 'fig-4-4-path-thesis-thesis-ideal.png'
set title 'Adjustment path (thesis-thesis-ideal)'
set xlabel 'x correction (m)'; set ylabel 'y correction (m)'; set size square; set grid
set label 1 'goal' at -0.908514,0.668624 point pt 3 ps 3 lc rgb 'red' offset 1,1
plot 'fig-4-4-path-thesis-thesis-ideal.dat' using 2:3 with linespoints pt 7 title 'correction after each contact', \
     '' using 2:3:1 with labels offset 1,1 notitle
