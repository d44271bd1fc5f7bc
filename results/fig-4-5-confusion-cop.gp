set terminal png size 700,600
set output 'fig-4-5-confusion-cop.png'
set title 'Improved (re-tared centre of pressure), airplane steps'
set xtics ('+x-off' 0, '-x-off' 1, '+y-off' 2, '-y-off' 3, 'none' 4); set ytics ('+x-off' 0, '-x-off' 1, '+y-off' 2, '-y-off' 3, 'none' 4)
set xlabel 'classified'; set ylabel 'actual offset'
set xrange [-0.5:4.5]; set yrange [4.5:-0.5]
set palette defined (0 'white', 1 'steelblue'); unset key
plot 'fig-4-5-confusion-cop.dat' using 1:2:3 with image, '' using 1:2:(sprintf('%d',$3)) with labels
