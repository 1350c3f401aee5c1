/* The plain C peer of `morphmatch bench dtw`: a banded DTW of two 128-frame, 3-channel series
 * (Euclidean frame distance, Sakoe-Chiba radius 13), two rows swapped by pointer; median of 301
 * timings of 100 calls. Build and run: cc -O2 -o /tmp/dtw benches/peers/dtw.c -lm && /tmp/dtw */
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <time.h>
#define L 128
#define R 13
static double now(){struct timespec t;clock_gettime(CLOCK_MONOTONIC,&t);return t.tv_sec*1e9+t.tv_nsec;}
static float dtw(const float*a,const float*b){
  static float A[L+2],B[L+2]; float*prev=A,*cur=B;
  for(int j=0;j<=L+1;j++){A[j]=INFINITY;B[j]=INFINITY;} prev[0]=0;
  for(int i=1;i<=L;i++){
    int lo=i-R<1?1:i-R, hi=i+R>L?L:i+R;
    cur[lo-1]=INFINITY;
    for(int j=lo;j<=hi;j++){
      float dx=a[3*(i-1)]-b[3*(j-1)],dy=a[3*(i-1)+1]-b[3*(j-1)+1],dz=a[3*(i-1)+2]-b[3*(j-1)+2];
      float d=sqrtf(dx*dx+dy*dy+dz*dz);
      float m=prev[j-1]; if(prev[j]<m)m=prev[j]; if(cur[j-1]<m)m=cur[j-1];
      cur[j]=d+m;
    }
    if(hi<L) cur[hi+1]=INFINITY;
    float*t=prev;prev=cur;cur=t;
  }
  return prev[L];
}
int main(){float a[3*L],b[3*L];srand(1);for(int i=0;i<3*L;i++){a[i]=rand()%100;b[i]=rand()%100;}
 double ts[301]; volatile float s=0;
 for(int k=0;k<301;k++){double t0=now();for(int r=0;r<100;r++)s+=dtw(a,b);ts[k]=(now()-t0)/100/1000;}
 int c(const void*x,const void*y){double d=*(double*)x-*(double*)y;return d<0?-1:d>0;}
 qsort(ts,301,sizeof(double),c); printf("naive C banded DTW 128x3 r13: median %.3f us\n",ts[150]);}
