# PSNR against time per frame for every method on one scene (pixtrace bench speedup).
#   gnuplot -c psnr_time.gp quality-cost.csv SCENE out.png
# The CSV is qualityCostCsv's: scene,method,parameter,seconds_per_frame,psnr,ssim,...
csv = ARG1; scene = ARG2; out = ARG3
set terminal pngcairo size 900,600 font ",11" noenhanced
set output out
set datafile separator ","
set key bottom right
set logscale x
set grid
set title sprintf("%s: PSNR against time per frame (reference = supersampling)", scene)
set xlabel "time per frame (s, log scale; filter and TAA include the 1-spp G-buffer render)"
set ylabel "PSNR (dB, sRGB)"
# A row's value when it belongs to the scene and method asked for, else NaN (gnuplot skips it).
pick(method, column) = (strcol(1) eq scene && strcol(2) eq method) ? column : NaN
plot csv skip 1 using (pick("ss", $4)):5 with linespoints pt 7 lc rgb "#1f77b4" title "supersampling N spp", \
     ''  skip 1 using (pick("ss", $4)):5:(sprintf("%d", $3)) with labels offset 0,1 tc rgb "#1f77b4" notitle, \
     ''  skip 1 using (pick("filter", $4)):5 with linespoints pt 5 lc rgb "#d62728" title "pixel-tracing filter, T frames", \
     ''  skip 1 using (pick("filter", $4)):5:(sprintf("T=%d", $3)) with labels offset 0,-1 tc rgb "#d62728" notitle, \
     ''  skip 1 using (pick("shinya93", $4)):5 with points pt 9 ps 1.6 lc rgb "#9467bd" title "previous method (SHINYA93)", \
     ''  skip 1 using (pick("taa", $4)):5 with points pt 13 ps 1.6 lc rgb "#2ca02c" title "TAA", \
     ''  skip 1 using (pick("1spp", $4)):5 with points pt 11 ps 1.6 lc rgb "#7f7f7f" title "1 spp"
