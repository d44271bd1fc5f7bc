set terminal png size 800,800
set output 'fig-4-4-path-cop-airplane-realistic.png'
set title 'Adjustment path (cop-airplane-realistic)'
set xlabel 'x correction (m)'; set ylabel 'y correction (m)'; set size square; set grid
set label 1 'goal' at -0.004435,0.001111 point pt 3 ps 3 lc rgb 'red' offset 1,1
plot 'fig-4-4-path-cop-airplane-realistic.dat' using 2:3 with linespoints pt 7 title 'correction after each contact', \
     '' using 2:3:1 with labels offset 1,1 notitle
