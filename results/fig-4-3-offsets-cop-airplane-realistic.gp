set terminal png size 800,800
set output 'fig-4-3-offsets-cop-airplane-realistic.png'
set title 'Target offsets by pushes (cop-airplane-realistic)'
set xlabel 'x offset (m)'; set ylabel 'y offset (m)'
set size square; set grid
plot 'fig-4-3-offsets-cop-airplane-realistic.dat' using 1:2:(0.5+sqrt($3)/2):($4>0?$3:1/0) with points pt 7 ps variable palette title 'success (size, colour: pushes)', \
     'fig-4-3-offsets-cop-airplane-realistic.dat' using ($4>0?1/0:$1):2 with points pt 2 ps 2 lc rgb 'red' title 'failure'
