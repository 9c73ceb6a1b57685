# Time per frame against triangle count (pixtrace bench complexity).
#   gnuplot -c complexity.gp complexity.csv out.png
# The CSV is complexityCsv's: scene,triangles,gbuffer_s,filter_s,ss_s,ss_spp,speed_up,previous_filter_s
csv = ARG1; out = ARG2
set terminal pngcairo size 900,600 font ",11" noenhanced
set output out
set datafile separator ","
set key top left
set logscale xy
set grid
set title "Scene-complexity sweep: time per frame against triangle count"
set xlabel "triangles (log scale)"
set ylabel "time per frame (s, log scale)"
stats csv skip 1 using 6 nooutput
spp = int(STATS_max)
plot csv skip 1 using 2:5 with linespoints pt 7 lc rgb "#1f77b4" title sprintf("supersampling %d spp", spp), \
     ''  skip 1 using 2:4 with linespoints pt 5 lc rgb "#d62728" title "pixel-tracing filter (full method)", \
     ''  skip 1 using 2:8 with linespoints pt 4 lc rgb "#ff7f0e" title "filter without re-shading (SHINYA93 settings)", \
     ''  skip 1 using 2:3 with linespoints pt 11 lc rgb "#7f7f7f" title "1-spp G-buffer render", \
     ''  skip 1 using 2:($3+$4) with linespoints pt 9 dt 2 lc rgb "#9467bd" title "1-spp render + filter"
